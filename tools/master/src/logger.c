/* The master's fmi2CallbackLogger: formats the printf-style message and passes the
 * finished string to the Rust side (fopid_master_log in loader.rs). Never reads a
 * NULL pointer; long messages are formatted into a heap buffer, not truncated. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

extern void fopid_master_log(void *env, const char *instance, int status, const char *category,
                             const char *message);

void fmi_master_logger(void *env, const char *instance, int status, const char *category,
                         const char *format, ...) {
    char small[1024];
    va_list args;
    int n;
    if (format == NULL) {
        fopid_master_log(env, instance, status, category, "(NULL message)");
        return;
    }
    va_start(args, format);
    n = vsnprintf(small, sizeof small, format, args);
    va_end(args);
    if (n < 0) {
        fopid_master_log(env, instance, status, category, format);
        return;
    }
    if ((size_t)n < sizeof small) {
        fopid_master_log(env, instance, status, category, small);
        return;
    }
    {
        char *big = (char *)malloc((size_t)n + 1);
        if (big == NULL) {
            fopid_master_log(env, instance, status, category, small);
            return;
        }
        va_start(args, format);
        vsnprintf(big, (size_t)n + 1, format, args);
        va_end(args);
        fopid_master_log(env, instance, status, category, big);
        free(big);
    }
}
