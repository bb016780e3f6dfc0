//! The TestBenchPlant FMU: every `fmi2*` function, from the one FMI layer.
pub mod model;

fmi2_slave::export_fmi2!(model::TestBenchPlant);

#[cfg(test)]
mod tests {
    // The process is checked as a whole when it is (re)built, at the end of initialization
    // and at the next step after a change: a family with its parameter, or family 0's
    // SOPTD model.
    fmi2_slave::fmu_crate_tests!(
        crate::model::TestBenchPlant,
        "../../data",
        joint = [
            "family",
            "plantParameter",
            "soptd_K",
            "soptd_L",
            "soptd_tau1",
            "soptd_tau2"
        ],
        descriptions = "../../modelDescription",
        readme = "../../README.md"
    );

    #[test]
    fn save_restore_continues_bit_for_bit_after_a_switch() {
        let t = target();
        let c = t.instantiate(false, false);
        assert!(!c.is_null());
        let api = t.api;
        // SAFETY: c is live; the value references are the plant's.
        unsafe {
            assert_eq!((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!((api.enter_initialization_mode)(c), 0);
            assert_eq!((api.exit_initialization_mode)(c), 0);
            let u = crate::model::vr::U;
            assert_eq!((api.set_real)(c, &u, 1, &1.0), 0);
            for k in 0..10 {
                assert_eq!((api.do_step)(c, k as f64 * 0.1, 0.1, 1), 0);
            }
            let family = crate::model::vr::FAMILY;
            let parameter = crate::model::vr::PARAMETER;
            assert_eq!((api.set_integer)(c, &family, 1, &0), 0);
            assert_eq!((api.set_real)(c, &parameter, 1, &0.37), 0);
            assert_eq!(t.save_restore(c, 1.0), Ok(()));
            (api.free_instance)(c);
        }
    }
}
