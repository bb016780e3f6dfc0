/* Repeated instantiate / run / free of an FMU shared library, for valgrind's leak check.
   Usage: leak LIBRARY.so GUID RESOURCE_URI */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef struct {
  void (*logger)(void *, const char *, int, const char *, const char *, ...);
  void *(*allocateMemory)(size_t, size_t);
  void (*freeMemory)(void *);
  void (*stepFinished)(void *, int);
  void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, int status, const char *category, const char *message, ...) {
  (void)env; (void)name; (void)status; (void)category; (void)message;
}

#define LOAD(name, ...) __typeof__(__VA_ARGS__) name = (__typeof__(__VA_ARGS__))dlsym(lib, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv) {
  if (argc != 4) { fprintf(stderr, "usage: leak LIBRARY GUID RESOURCE_URI\n"); return 2; }
  void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
  LOAD(fmi2Instantiate, fmi2Component (*)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, int, int));
  LOAD(fmi2FreeInstance, void (*)(fmi2Component));
  LOAD(fmi2SetupExperiment, fmi2Status (*)(fmi2Component, int, double, double, int, double));
  LOAD(fmi2EnterInitializationMode, fmi2Status (*)(fmi2Component));
  LOAD(fmi2ExitInitializationMode, fmi2Status (*)(fmi2Component));
  LOAD(fmi2DoStep, fmi2Status (*)(fmi2Component, double, double, int));
  LOAD(fmi2GetReal, fmi2Status (*)(fmi2Component, const fmi2ValueReference *, size_t, double *));
  LOAD(fmi2SetReal, fmi2Status (*)(fmi2Component, const fmi2ValueReference *, size_t, const double *));
  LOAD(fmi2GetFMUstate, fmi2Status (*)(fmi2Component, fmi2FMUstate *));
  LOAD(fmi2FreeFMUstate, fmi2Status (*)(fmi2Component, fmi2FMUstate *));
  LOAD(fmi2Terminate, fmi2Status (*)(fmi2Component));
  fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  int failures = 0;
  for (int i = 0; i < 200; i++) {
    fmi2Component c = fmi2Instantiate("leak", 1, argv[2], argv[3], &cb, 0, 1);
    if (!c) { fprintf(stderr, "instantiate failed\n"); return 1; }
    failures += fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) != 0;
    failures += fmi2EnterInitializationMode(c) != 0;
    failures += fmi2ExitInitializationMode(c) != 0;
    fmi2ValueReference vr = 0;
    double one = 1.0, v = 0.0;
    failures += fmi2SetReal(c, &vr, 1, &one) != 0;
    for (int k = 0; k < 20; k++) {
      failures += fmi2DoStep(c, k * 0.05, 0.05, 1) != 0;
      failures += fmi2GetReal(c, &vr, 1, &v) != 0;
    }
    fmi2FMUstate s = NULL;
    failures += fmi2GetFMUstate(c, &s) != 0;
    failures += fmi2FreeFMUstate(c, &s) != 0;
    failures += fmi2DoStep(c, 0.0, -1.0, 1) != 3; /* misuse answers fmi2Error */
    failures += fmi2Terminate(c) != 0;
    fmi2FreeInstance(c);
    fmi2FreeInstance(c); /* freeing twice is guarded */
  }
  /* No dlclose: the library's one-time statics (the instance registry) stay reachable, so
     anything valgrind calls lost was lost per instance. */
  if (failures) { fprintf(stderr, "%d calls returned an unexpected status\n", failures); return 1; }
  printf("leak: 200 instantiate/run/free cycles of %s\n", argv[1]);
  return 0;
}
