//! The exported symbols, from one list (`fmi2_function_list!`): `export_fmi2!(Model)`
//! defines one `extern "C" fn fmi2*` per generic function of `functions`, and `Api` holds
//! the same functions as pointers, for the layer's tests. A function's signature is
//! written twice, in `functions` and in the list; the compiler checks that they agree.
//! An FMI 3.0 export would be a sibling of this module with its own list.

use super::*;

/// Every FMI 2.0 common and co-simulation function: exported name, generic function,
/// parameters, result. Hands the list, after `$pass`, to the macro `$then`.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_function_list {
    ($then:path, $($pass:tt)*) => {
        $then! { ($($pass)*)
            fmi2GetTypesPlatform get_types_platform () -> *const ::std::ffi::c_char;
            fmi2GetVersion get_version () -> *const ::std::ffi::c_char;
            fmi2SetDebugLogging set_debug_logging (c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status;
            fmi2Instantiate instantiate (name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String, f: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging: fmi2Boolean) -> fmi2Component;
            fmi2FreeInstance free_instance (c: fmi2Component) -> ();
            fmi2SetupExperiment setup_experiment (c: fmi2Component, td: fmi2Boolean, tol: fmi2Real, start: fmi2Real, sd: fmi2Boolean, stop: fmi2Real) -> fmi2Status;
            fmi2EnterInitializationMode enter_initialization_mode (c: fmi2Component) -> fmi2Status;
            fmi2ExitInitializationMode exit_initialization_mode (c: fmi2Component) -> fmi2Status;
            fmi2Terminate terminate (c: fmi2Component) -> fmi2Status;
            fmi2Reset reset (c: fmi2Component) -> fmi2Status;
            fmi2GetReal get_real (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status;
            fmi2GetInteger get_integer (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status;
            fmi2GetBoolean get_boolean (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status;
            fmi2GetString get_string (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status;
            fmi2SetReal set_real (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status;
            fmi2SetInteger set_integer (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status;
            fmi2SetBoolean set_boolean (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status;
            fmi2SetString set_string (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status;
            fmi2GetFMUstate get_fmu_state (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
            fmi2SetFMUstate set_fmu_state (c: fmi2Component, s: fmi2FMUstate) -> fmi2Status;
            fmi2FreeFMUstate free_fmu_state (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
            fmi2SerializedFMUstateSize serialized_fmu_state_size (c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status;
            fmi2SerializeFMUstate serialize_fmu_state (c: fmi2Component, s: fmi2FMUstate, b: *mut fmi2Byte, size: usize) -> fmi2Status;
            fmi2DeSerializeFMUstate deserialize_fmu_state (c: fmi2Component, b: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status;
            fmi2GetDirectionalDerivative get_directional_derivative (c: fmi2Component, u: *const fmi2ValueReference, nu: usize, z: *const fmi2ValueReference, nz: usize, dv: *const fmi2Real, dz: *mut fmi2Real) -> fmi2Status;
            fmi2SetRealInputDerivatives set_real_input_derivatives (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, o: *const fmi2Integer, v: *const fmi2Real) -> fmi2Status;
            fmi2GetRealOutputDerivatives get_real_output_derivatives (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, o: *const fmi2Integer, v: *mut fmi2Real) -> fmi2Status;
            fmi2DoStep do_step (c: fmi2Component, t: fmi2Real, h: fmi2Real, np: fmi2Boolean) -> fmi2Status;
            fmi2CancelStep cancel_step (c: fmi2Component) -> fmi2Status;
            fmi2GetStatus get_status (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status;
            fmi2GetRealStatus get_real_status (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status;
            fmi2GetIntegerStatus get_integer_status (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status;
            fmi2GetBooleanStatus get_boolean_status (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status;
            fmi2GetStringStatus get_string_status (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status;
        }
    };
}

/// Defines `Api` from the list.
macro_rules! api_struct {
    (() $($export:ident $generic:ident ($($arg:ident : $ty:ty),*) -> $ret:ty;)*) => {
        /// The exported functions as Rust function pointers, for the layer's own tests
        /// (`testing`), which drive an FMU through exactly the C ABI an importer uses.
        #[derive(Clone, Copy)]
        pub struct Api {
            $(pub $generic: unsafe extern "C" fn($($ty),*) -> $ret,)*
        }
    };
}

crate::fmi2_function_list! { api_struct, }

/// The exports of one model from the list (used by `export_fmi2!`).
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_export_functions {
    (($model:ty) $($export:ident $generic:ident ($($arg:ident : $ty:ty),*) -> $ret:ty;)*) => {
        #[allow(non_snake_case, unused_unsafe, clippy::missing_safety_doc)]
        pub mod fmi2_exports {
            use super::*;
            use $crate::fmi2::*;
            type M = $model;

            $(
                #[no_mangle]
                pub unsafe extern "C" fn $export($($arg: $ty),*) -> $ret {
                    // SAFETY: the importer's FMI 2.0 contract for this function is the
                    // generic function's `# Safety`; it checks the component against the
                    // registry and every other pointer before it uses them.
                    unsafe { $crate::ffi::$generic::<M>($($arg),*) }
                }
            )*

            /// The exports as function pointers, for `fmi2_slave::testing`.
            pub fn api() -> $crate::ffi::Api {
                $crate::ffi::Api { $($generic: $export,)* }
            }
        }
    };
}

/// Exports every FMI 2.0 common and co-simulation function for a model type.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::fmi2_function_list! { $crate::fmi2_export_functions, $model }
    };
}
