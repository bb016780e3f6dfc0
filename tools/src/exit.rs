//! One exit-status convention for every `fopid` subcommand (the top-level `--help` and the
//! README state it; `tests/python/test_cli.py` checks each kind).

/// Success: every loop computed, tuned or simulated is stable and does what it should.
pub const OK: u8 = 0;
/// A run could not finish: an FMU stopped it (fmi2Discard, fmi2Error or fmi2Fatal; the
/// results up to that time are kept).
pub const RUN_STOPPED: u8 = 1;
/// Bad input: a usage error, or a file or option with an error; the message says what to
/// fix. (clap's own usage errors are 2 as well.)
pub const BAD_INPUT: u8 = 2;
/// A result that must not pass silently: a loop that diverges, is unstable or does not hold
/// its set-point, or a design with a problem. The text, the JSON and this status all say so.
pub const BAD_RESULT: u8 = 3;

/// The convention as the top-level `--help` prints it.
pub const HELP: &str = "Exit status (every subcommand): 0 success; 1 a run an FMU stopped (Discard, Error or Fatal; \
the results so far are kept); 2 bad input (the message says what to fix); 3 a result that must not pass: a loop that \
diverged, is unstable or does not track, or a design with a problem.";

/// The status of work that ran: a run an FMU stopped comes first (its results are
/// incomplete, so a judgement of them is not the news), then a bad result, else success.
pub fn of_outcome(stopped_runs: usize, bad_results: usize) -> u8 {
    if stopped_runs > 0 {
        RUN_STOPPED
    } else if bad_results > 0 {
        BAD_RESULT
    } else {
        OK
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stopped_run_outranks_a_bad_result() {
        assert_eq!(of_outcome(0, 0), OK);
        assert_eq!(of_outcome(0, 2), BAD_RESULT);
        assert_eq!(of_outcome(1, 0), RUN_STOPPED);
        assert_eq!(of_outcome(1, 5), RUN_STOPPED);
    }
}
