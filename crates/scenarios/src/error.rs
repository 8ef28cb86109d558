//! The error type of arthro-scenarios.

use thiserror::Error;

/// Errors of the controls, restraints and the quasi-static solver.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// A parameter is out of its physical range; fix the named parameter.
    #[error("invalid parameter {name}: {value} ({reason})")]
    InvalidParameter {
        /// The parameter's name, as in the documentation.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The joint model could not be evaluated at a pose (for example the contact evaluation
    /// failed); the message says why and where.
    #[error("joint model evaluation failed at {at}: {message}")]
    Model {
        /// Where in the solve the evaluation failed (iteration, coordinates).
        at: String,
        /// The model's own message.
        message: String,
    },
    /// The contact model could not be evaluated at a pose: the contact pass failed, or some
    /// elements' pressure law did (`detail` says how many and which first). The contact error
    /// is the [`std::error::Error::source`].
    #[error("joint model evaluation failed at {at}: {detail}{source}")]
    Contact {
        /// The coordinates at which the evaluation failed.
        at: String,
        /// Empty when the pass itself failed, else `<n> element(s) failed, first element <i>: `.
        detail: String,
        /// The contact pass's error (for failed elements, the first element's).
        #[source]
        source: arthro_contact::ContactError,
    },
    /// The model returned a non-finite generalized force or derivative; check the model inputs
    /// at the named coordinates.
    #[error("joint model returned a non-finite value at {at}")]
    NonFinite {
        /// Where in the solve the value appeared.
        at: String,
    },
    /// A frame did not converge or lost contact; its residuals say where. Use a closer starting
    /// pose, smaller steps, or check that the loads can be carried by the model.
    #[error(
        "frame {status} after {iterations} iterations: largest residual {residual:.6e} {} in {dof}{}",
        residual_unit(dof),
        status_hint(status)
    )]
    FrameFailed {
        /// The frame's status (`not converged` or `no contact`).
        status: String,
        /// Newton iterations used.
        iterations: usize,
        /// The DOF with the largest residual relative to its tolerance.
        dof: &'static str,
        /// That residual, N or N*mm.
        residual: f64,
    },
    /// A trial lacks a channel the driver needs. Add the channel (all twelve canonical
    /// channels are needed: the six joint coordinates and the six load components).
    #[error(
        "{}: no channel `{channel}` (the driver needs all twelve canonical channels)",
        trial_label(trial)
    )]
    MissingChannel {
        /// The trial's name.
        trial: String,
        /// The missing channel's CSV header name.
        channel: &'static str,
    },
    /// A trial sample is NaN or infinite. Fill or cut the gap before simulating.
    #[error(
        "{}: frame {frame} (t = {time_s} s): `{channel}` is not finite ({value})",
        trial_label(trial)
    )]
    NonFiniteSample {
        /// The trial's name.
        trial: String,
        /// 0-based frame index.
        frame: usize,
        /// The frame's time, s.
        time_s: f64,
        /// The channel's CSV header name.
        channel: &'static str,
        /// The sample.
        value: f64,
    },
    /// A left-knee trial was given without mirroring; the models are right knees. Mirror it
    /// first (`Trial::mirrored_x`).
    #[error(
        "{} is a left knee not mirrored into the right-knee frame (use Trial::mirrored_x)",
        trial_label(trial)
    )]
    UnmirroredLeftKnee {
        /// The trial's name.
        trial: String,
    },
    /// Frames of a simulated trial failed; the first is named. Look at the frame reports
    /// (`SimulatedTrial::failures`) and at the trial's loads and kinematics there.
    #[error(
        "{}: {failed} of {frames} frames failed; first frame {frame} (t = {time_s} s): {status}, largest residual {residual:.6e} {} in {dof}{}",
        trial_label(trial),
        residual_unit(dof),
        status_hint(status)
    )]
    TrialFailed {
        /// The trial's name.
        trial: String,
        /// Number of failed frames.
        failed: usize,
        /// Number of frames.
        frames: usize,
        /// 0-based index of the first failed frame.
        frame: usize,
        /// Its time, s.
        time_s: f64,
        /// Its status (`not converged`, `no contact`, `model error: ...`).
        status: String,
        /// The DOF with the largest residual relative to its tolerance.
        dof: &'static str,
        /// That residual, N or N*mm.
        residual: f64,
    },
    /// A name (of a ligament, for example) is not usable; the reason says why.
    #[error("invalid name {name:?}: {reason}")]
    InvalidName {
        /// The name.
        name: String,
        /// What a name must satisfy.
        reason: &'static str,
    },
    /// A trial to be low-passed is not evenly sampled at the filter's rate
    /// ([`crate::low_pass_trial`]). Design the filter for the trial's rate, or resample the
    /// trial evenly (`Trial::resample_evenly`) first.
    #[error(
        "{}: sampled at {}, the filter is designed for {filter_hz} Hz",
        trial_label(trial),
        trial_hz.map_or("an uneven rate".to_string(), |hz| format!("{hz} Hz"))
    )]
    FilterRate {
        /// The trial's name.
        trial: String,
        /// Its sampling rate (Hz), `None` if unevenly spaced.
        trial_hz: Option<f64>,
        /// The filter's sampling rate (Hz).
        filter_hz: f64,
    },
    /// A trial's channel could not be filtered ([`crate::low_pass_trial`]): too few samples for
    /// the filter's padding, or a NaN or infinite sample.
    #[error(
        "{}: channel `{channel}` cannot be filtered: {source}",
        trial_label(trial)
    )]
    Filter {
        /// The trial's name.
        trial: String,
        /// The channel's name.
        channel: String,
        /// arthro-signal's reason.
        source: arthro_signal::SignalError,
    },
    /// Building the output trial failed (arthro-data's message says why).
    #[error("output trial: {0}")]
    Data(#[from] arthro_data::DataError),
}

/// `trial `S1 walking`` for a named trial; `unnamed trial` for one whose metadata has neither
/// subject nor activity (named `trial` by [`crate::driver::trial_name`]).
fn trial_label(name: &str) -> String {
    if name == "trial" || name.is_empty() {
        "unnamed trial".to_string()
    } else {
        format!("trial `{name}`")
    }
}

/// The unit of a residual in a DOF named by [`arthro_geometry::Dof::name`]: N*mm for the
/// rotations, N for the translations.
fn residual_unit(dof: &str) -> &'static str {
    match dof {
        "FE" | "AA" | "IE" => "N*mm",
        _ => "N",
    }
}

/// What to check when a frame lost contact (empty for any other status).
fn status_hint(status: &str) -> &'static str {
    if status == "no contact" {
        " (the femur is clear of the insert: start it closer, at a lower SI in mm, and check that \
         the axial load is compressive, a negative `force_si_N`)"
    } else {
        ""
    }
}
