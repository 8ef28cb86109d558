//! The one mapping between a [`Trial`]'s canonical channels and per-frame [`FrameTargets`].

use arthro_data::{CanonicalChannel, Trial};

use crate::control::FrameTargets;
use crate::error::ScenarioError;

/// The name of a trial from its metadata (`subject activity`), or `trial`.
pub fn trial_name(trial: &Trial) -> String {
    let parts: Vec<&str> = [&trial.metadata.subject, &trial.metadata.activity]
        .into_iter()
        .flatten()
        .map(String::as_str)
        .collect();
    if parts.is_empty() {
        "trial".to_string()
    } else {
        parts.join(" ")
    }
}

/// The targets of every frame of `trial` (see the module documentation for the mapping).
///
/// # Errors
/// [`ScenarioError::MissingChannel`] when a canonical channel is absent,
/// [`ScenarioError::NonFiniteSample`] for a NaN or infinite sample,
/// [`ScenarioError::UnmirroredLeftKnee`] for a left knee not yet mirrored.
pub fn frame_targets(trial: &Trial) -> Result<Vec<FrameTargets>, ScenarioError> {
    frame_targets_named(&trial_name(trial), trial)
}

pub(super) fn frame_targets_named(
    name: &str,
    trial: &Trial,
) -> Result<Vec<FrameTargets>, ScenarioError> {
    if trial.is_unmirrored_left_knee() {
        return Err(ScenarioError::UnmirroredLeftKnee {
            trial: name.to_string(),
        });
    }
    let mut columns = Vec::with_capacity(12);
    for c in CanonicalChannel::ALL {
        let values = trial
            .canonical(c)
            .ok_or_else(|| ScenarioError::MissingChannel {
                trial: name.to_string(),
                channel: c.name(),
            })?;
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(ScenarioError::NonFiniteSample {
                trial: name.to_string(),
                frame: k,
                time_s: trial.time_s()[k],
                channel: c.name(),
                value: values[k],
            });
        }
        columns.push(values);
    }
    Ok((0..trial.len())
        .map(|k| FrameTargets::from_canonical(std::array::from_fn(|i| columns[i][k])))
        .collect())
}

/// A trial of the twelve canonical channels from per-frame targets on the time base `time_s`
/// (s): the inverse of [`frame_targets`] ([`FrameTargets::to_canonical`]), without metadata.
///
/// # Errors
/// arthro-data's error when the time base is invalid or its length differs from the number of
/// targets.
pub fn trial_from_targets(
    time_s: Vec<f64>,
    targets: &[FrameTargets],
) -> Result<Trial, arthro_data::DataError> {
    let values: Vec<[f64; 12]> = targets.iter().map(FrameTargets::to_canonical).collect();
    let mut trial = Trial::new(time_s)?;
    for (i, c) in CanonicalChannel::ALL.into_iter().enumerate() {
        trial = trial.with_canonical(c, values.iter().map(|v| v[i]).collect())?;
    }
    Ok(trial)
}
