//! The FopidController FMU: every `fmi2*` function, from the one FMI layer.
pub mod model;

fmi2_slave::export_fmi2!(model::FopidController);

#[cfg(test)]
mod tests {
    // The fractional operators' settings are checked together when the controller is built
    // (Oustaloup's wHigh >= 10 wLow, with wHigh = 0 meaning 2/sampleStep; GL's memory >=
    // sampleStep), at the end of initialization.
    fmi2_slave::fmu_crate_tests!(
        crate::model::FopidController,
        "../../data",
        joint = ["wLow", "wHigh", "sampleStep", "glMemory"],
        descriptions = "../../modelDescription",
        readme = "../../README.md"
    );

    #[test]
    fn a_designs_actuator_limits_are_the_fmus_starts() {
        // What `fopid design` packages for a process with [actuator] min and max.
        let json = r#"{"limitOutput": true, "uMin": 0.0, "uMax": 36.0}"#;
        assert_eq!(target().check_start_overrides(json), Ok(()));
        // A bad file is refused at fmi2Instantiate, with the reason.
        let info = <crate::model::FopidController as fmi2_slave::CoSimulation>::info();
        let e = fmi2_slave::description::StartOverrides::parse(info, r#"{"uMax": "36"}"#).unwrap_err();
        assert!(e.contains("not a Real value"), "{e}");
        let e = fmi2_slave::description::StartOverrides::parse(info, r#"{"u": 1.0}"#).unwrap_err();
        assert!(e.contains("not a parameter"), "{e}");
        let e = fmi2_slave::description::StartOverrides::parse(info, r#"{"uMix": 1.0}"#).unwrap_err();
        assert!(e.contains("not a variable"), "{e}");
    }

    #[test]
    fn instances_on_threads_are_independent() {
        // Two threads each run their own instance with different set-points; each must
        // match a lone instance run with the same inputs.
        let run = |r: f64| -> Vec<u64> {
            let t = target();
            let c = t.instantiate(false, false);
            let api = t.api;
            let mut out = Vec::new();
            // SAFETY: c is live for the whole closure.
            unsafe {
                (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0);
                (api.enter_initialization_mode)(c);
                (api.exit_initialization_mode)(c);
                let (vr_r, vr_u) = (crate::model::vr::R, crate::model::vr::U);
                (api.set_real)(c, &vr_r, 1, &r);
                for k in 0..500 {
                    let mut u = 0.0;
                    assert_eq!((api.get_real)(c, &vr_u, 1, &mut u), 0);
                    out.push(u.to_bits());
                    assert_eq!((api.do_step)(c, k as f64 * 0.05, 0.05, 1), 0);
                }
                (api.free_instance)(c);
            }
            out
        };
        let alone = (run(1.0), run(-2.0));
        let a = std::thread::spawn(move || run(1.0));
        let b = std::thread::spawn(move || run(-2.0));
        assert_eq!((a.join().unwrap(), b.join().unwrap()), alone);
    }
}
