//! The WaterHeater's physics against the example it is the process of: at each of the
//! example's flows (its 6 design points and 5 check points) the small-signal step response
//! of the measured temperature to the heating power matches that point's transfer function
//! (`examples/water-heater.toml`) within 1 % of its gain.
#![forbid(unsafe_code)]

use fopid_tests::root;
use plant_science::step_response;
use water_heater_science::{Inputs, Parameters, WaterHeater};

/// Three residence times of the linearized heater at the flow q (s).
fn horizon_at(q: f64) -> f64 {
    let (_, lags, delay) = Parameters::EXAMPLE.linearized(q);
    (3.0 * (delay + lags.iter().sum::<f64>())).ceil()
}

/// The largest deviation of a heater with `parameters`' response to a 1 kW step in P, from
/// P = 10 kW at the point's flow, from the point's transfer function, relative to its gain.
fn linearization_error(point: &fopid_tools::design::file::OperatingPoint, parameters: Parameters) -> f64 {
    let q = point.at.expect("the example's points give the flow");
    let h = 0.05;
    let expected = step_response(&point.process, h, horizon_at(q));
    let base = Inputs {
        power: 10.0,
        flow: q,
        t_in: 15.0,
    };
    let mut heater = WaterHeater::at_steady_state(parameters, base, 0.0).unwrap();
    let t0 = heater.sensor;
    let stepped = Inputs { power: 11.0, ..base };
    let mut worst: f64 = 0.0;
    for (k, e) in expected.iter().enumerate() {
        worst = worst.max((heater.sensor - t0 - e).abs() / point.process.gain);
        if k + 1 < expected.len() {
            heater.advance(stepped, h).unwrap();
        }
    }
    worst
}

#[test]
fn the_small_signal_response_is_the_examples_transfer_function_at_every_flow() {
    let file = fopid_tools::design::file::read(&root().join("examples/water-heater.toml")).unwrap();
    assert_eq!((file.points.len(), file.checks.len()), (6, 5));
    for point in file.points.iter().chain(&file.checks) {
        let error = linearization_error(point, Parameters::EXAMPLE);
        // Measured: 4e-6 to 3.5e-5 (the example's coefficients are rounded to 4-5 digits).
        assert!(
            error < 0.01,
            "{}: the step response differs by {:.2} % of the gain",
            point.name,
            100.0 * error
        );
    }
}

#[test]
fn a_wrong_physics_would_fail_the_check() {
    // The same check on a heater whose pipe is 10 % longer: the delay is off by 10 %,
    // which the step response shows by more than 1 % of the gain.
    let file = fopid_tools::design::file::read(&root().join("examples/water-heater.toml")).unwrap();
    let longer = Parameters {
        v_pipe: 0.44,
        ..Parameters::EXAMPLE
    };
    let error = linearization_error(&file.points[2], longer);
    assert!(error > 0.01, "{error}");
}
