//! Low-pass filtering of a whole [`Trial`] before it is simulated: the first step of the data
//! flow (`Trial --zero-lag low-pass--> filtered Trial --> simulate_trial`).
//!
//! arthro-data (the trial model) and arthro-signal (the filters) are both leaves and know nothing
//! of each other; the call that joins them lives here, next to the driver that consumes the
//! filtered trial.

use arthro_data::Trial;
use arthro_signal::ZeroLagFilter;

use crate::driver::trial_name;
use crate::error::ScenarioError;

/// Relative tolerance between the trial's sampling rate and the filter's.
const RATE_TOLERANCE: f64 = 1e-6;

/// `trial` with every channel (loads, kinematics and any other) passed through `filter`
/// (arthro-signal's zero-lag forward-backward filter, padded as scipy's `sosfiltfilt`); the time
/// base, the channel names and units, and the metadata are kept.
///
/// `filter` must be designed for the trial's sampling rate (`Trial::sampling_rate_hz`, within a
/// relative 1e-6).
///
/// ```
/// use arthro_data::{CanonicalChannel, Trial};
/// use arthro_scenarios::low_pass_trial;
/// use arthro_signal::{FilterKind, ZeroLagDesign, ZeroLagFilter};
///
/// // 1 s at 100 Hz: a 2 Hz signal with 30 Hz noise on top.
/// let time_s: Vec<f64> = (0..100).map(|i| i as f64 / 100.0).collect();
/// let tau = std::f64::consts::TAU;
/// let force: Vec<f64> = time_s
///     .iter()
///     .map(|t| -1000.0 + 100.0 * (tau * 2.0 * t).sin() + 20.0 * (tau * 30.0 * t).sin())
///     .collect();
/// let trial = Trial::new(time_s)?.with_canonical(CanonicalChannel::ForceSi, force)?;
/// // Winter's 4th-order zero-lag Butterworth, -3 dB at 6 Hz.
/// let filter = ZeroLagFilter::new(
///     ZeroLagDesign::WinterCorrected { order_total: 4 },
///     FilterKind::LowPass,
///     6.0,
///     100.0,
/// )?;
/// let smooth = low_pass_trial(&trial, &filter)?;
/// assert_eq!(smooth.len(), trial.len());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`ScenarioError::FilterRate`] when the trial is not evenly sampled or its rate differs from
/// the filter's; [`ScenarioError::Filter`] naming the channel that could not be filtered (too
/// short for the padding, or not finite).
pub fn low_pass_trial(trial: &Trial, filter: &ZeroLagFilter) -> Result<Trial, ScenarioError> {
    let filter_hz = filter.fs_hz();
    let trial_hz = trial.sampling_rate_hz();
    if !trial_hz.is_some_and(|hz| (hz - filter_hz).abs() <= RATE_TOLERANCE * filter_hz) {
        return Err(ScenarioError::FilterRate {
            trial: trial_name(trial),
            trial_hz,
            filter_hz,
        });
    }
    let mut out = trial.clone();
    for channel in trial.channels() {
        let filtered = filter
            .apply(channel.values())
            .map_err(|source| ScenarioError::Filter {
                trial: trial_name(trial),
                channel: channel.name().to_string(),
                source,
            })?;
        out.values_mut(channel.name())
            .expect("the channel was copied from the same trial")
            .copy_from_slice(&filtered);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arthro_data::CanonicalChannel;
    use arthro_signal::{FilterKind, ZeroLagDesign};

    fn trial(n: usize, fs: f64) -> Trial {
        let time_s: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let mut t = Trial::new(time_s.clone()).unwrap();
        for (k, c) in CanonicalChannel::ALL.into_iter().enumerate() {
            // A different slow wave plus 25 Hz noise per channel.
            let v = time_s
                .iter()
                .map(|t| {
                    let w = std::f64::consts::TAU * t;
                    (k as f64 + 1.0) * (w * (0.5 + k as f64 * 0.3)).sin() + 0.3 * (w * 25.0).cos()
                })
                .collect();
            t = t.with_canonical(c, v).unwrap();
        }
        t.with_channel("cop_ml_mm", "mm", (0..n).map(|i| (i % 7) as f64).collect())
            .unwrap()
    }

    #[test]
    fn every_channel_equals_the_signal_filter_applied_to_it_alone() {
        let fs = 100.0;
        let t = trial(150, fs);
        let filter =
            ZeroLagFilter::new(ZeroLagDesign::ScipyOrder(4), FilterKind::LowPass, 6.0, fs).unwrap();
        let out = low_pass_trial(&t, &filter).unwrap();
        assert_eq!(out.time_s(), t.time_s());
        assert_eq!(out.metadata, t.metadata);
        assert_eq!(out.channels().len(), t.channels().len());
        for c in t.channels() {
            // The reference: arthro-signal's filter (itself checked against scipy's
            // sosfiltfilt) run on the column by itself; bit-identical, not merely close.
            let expected = filter.apply(c.values()).unwrap();
            let got = out.values(c.name()).unwrap();
            assert_eq!(got, expected.as_slice(), "{}", c.name());
            assert_eq!(out.channel(c.name()).unwrap().unit(), c.unit());
            // And the filter did something: the 25 Hz noise is gone.
            assert_ne!(got, c.values(), "{}", c.name());
        }
    }

    #[test]
    fn a_rate_mismatch_or_a_too_short_trial_is_an_error_naming_it() {
        let t = trial(150, 100.0);
        let at_200 = ZeroLagFilter::new(
            ZeroLagDesign::ScipyOrder(4),
            FilterKind::LowPass,
            6.0,
            200.0,
        )
        .unwrap();
        let err = low_pass_trial(&t, &at_200).unwrap_err().to_string();
        assert!(err.contains("100") && err.contains("200"), "{err}");
        let at_100 = ZeroLagFilter::new(
            ZeroLagDesign::ScipyOrder(4),
            FilterKind::LowPass,
            6.0,
            100.0,
        )
        .unwrap();
        let err = low_pass_trial(&trial(5, 100.0), &at_100)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("unnamed trial") && err.contains("fe_deg"),
            "{err}"
        );
    }
}
