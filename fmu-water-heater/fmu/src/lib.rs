//! The WaterHeater FMU: every `fmi2*` function, from the one FMI layer.
pub mod model;

fmi2_slave::export_fmi2!(model::WaterHeater);

#[cfg(test)]
mod tests {
    // Each parameter is checked when it is set, so no variable is checked only together
    // with others; the heater reads no resources (its crate folder is the location given).
    fmi2_slave::fmu_crate_tests!(
        crate::model::WaterHeater,
        ".",
        joint = [],
        descriptions = "../../modelDescription",
        readme = "../../README.md",
        needs_resources = false
    );

    #[test]
    fn save_restore_continues_bit_for_bit_under_a_changing_flow() {
        let t = target();
        let c = t.instantiate(false, false);
        assert!(!c.is_null());
        let api = t.api;
        // SAFETY: c is live; the value references are the heater's.
        unsafe {
            assert_eq!((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!((api.enter_initialization_mode)(c), 0);
            assert_eq!((api.exit_initialization_mode)(c), 0);
            let (p, q) = (crate::model::vr::P, crate::model::vr::Q);
            assert_eq!((api.set_real)(c, &p, 1, &12.0), 0);
            for k in 0..40 {
                let flow = 0.05 + 0.005 * k as f64;
                assert_eq!((api.set_real)(c, &q, 1, &flow), 0);
                assert_eq!((api.do_step)(c, k as f64 * 0.1, 0.1, 1), 0);
            }
            assert_eq!(t.save_restore(c, 4.0), Ok(()));
            (api.free_instance)(c);
        }
    }
}
