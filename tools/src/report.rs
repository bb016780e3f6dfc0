//! The README's table of the 38 reduced models and tuned controllers, generated from the
//! shipped data (a test checks that the README holds exactly this text).

use crate::pipeline::{ReducedPlant, TunedFile};
use std::fmt::Write;

pub fn markdown_table(reduced: &[ReducedPlant], tuned: &TunedFile) -> String {
    let mut s = String::new();
    s.push_str(
        "| plant | K | L | τ1 | τ2 | J_nyq | step err | PID Kp, Ki, Kd | J_PID | ITAE_PID | \
         FOPID Kp, Ki, Kd, λ, μ | J_FOPID | ITAE_FOPID |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (r, t) in reduced.iter().zip(&tuned.plants) {
        let (p, f) = (&t.pid, &t.fopid);
        let _ = writeln!(
            s,
            "| P{}({}) | {:.4} | {:.4} | {:.4} | {:.4} | {:.2e} | {:.4} | {:.3}, {:.3}, {:.3} | {:.4} | {:.4} | \
             {:.3}, {:.3}, {:.3}, {:.3}, {:.3} | {:.4} | {:.4} |",
            r.family,
            r.parameter,
            r.model.k,
            r.model.l,
            r.model.tau1,
            r.model.tau2,
            r.j_nyquist,
            r.step_error,
            p.params.kp,
            p.params.ki,
            p.params.kd,
            p.cost.j,
            p.cost.itae,
            f.params.kp,
            f.params.ki,
            f.params.kd,
            f.params.lambda,
            f.params.mu,
            f.cost.j,
            f.cost.itae,
        );
    }
    s
}
