//! The TestBenchPlant FMU: every `fmi2*` function, from the one FMI layer.
fmi2_slave::export_fmi2!(fmu_plant::fmu::TestBenchPlant);

#[cfg(test)]
mod tests {
    use fmi2_slave::testing::{call, Target};
    use proptest::prelude::*;

    fn target() -> Target {
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
        Target {
            api: super::fmi2_exports::api(),
            info: &fmu_plant::fmu::INFO,
            resources: data.canonicalize().unwrap(),
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
        #[test]
        fn random_call_sequences_keep_the_contract(calls in proptest::collection::vec(call(), 1..60)) {
            prop_assert_eq!(target().run(&calls), Ok(()));
        }
    }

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
            let u = fmu_plant::fmu::vr::U;
            assert_eq!((api.set_real)(c, &u, 1, &1.0), 0);
            for k in 0..10 {
                assert_eq!((api.do_step)(c, k as f64 * 0.1, 0.1, 1), 0);
            }
            let family = fmu_plant::fmu::vr::FAMILY;
            let parameter = fmu_plant::fmu::vr::PARAMETER;
            assert_eq!((api.set_integer)(c, &family, 1, &0), 0);
            assert_eq!((api.set_real)(c, &parameter, 1, &0.37), 0);
            assert_eq!(t.save_restore(c, 1.0), Ok(()));
            (api.free_instance)(c);
        }
    }
}
