//! The `Trial` model: a time base in seconds and named channels with units, plus metadata.
//!
//! The canonical channels are the six joint coordinates and the six load components of the
//! tibiofemoral joint, with the CSV header names of [`CanonicalChannel::name`]. Loads are what
//! the femur exerts on the tibial component, at the tibial origin, in the tibial frame
//! (+x lateral, +y anterior, +z superior for a right knee); `force_si_N` is negative in
//! compression, as in CAMS-Knee.

use std::path::Path;

use crate::error::DataError;
use crate::table::NumericTable;

/// Name of the time column in canonical CSV files (seconds).
pub const TIME_COLUMN: &str = "time_s";

/// Which knee a trial was recorded on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Left knee.
    Left,
    /// Right knee.
    Right,
}

impl Side {
    /// `"left"` or `"right"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// Parses `left`/`right`/`l`/`r` (any case).
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "left" | "l" => Some(Side::Left),
            "right" | "r" => Some(Side::Right),
            _ => None,
        }
    }

    /// The side from a CAMS-Knee subject code, whose last letter is the side (`K1L` is a left
    /// knee, `K5R` a right knee); `None` if the code does not end in `L` or `R`.
    pub fn from_subject_code(code: &str) -> Option<Self> {
        match code.trim().chars().last()? {
            'L' | 'l' => Some(Side::Left),
            'R' | 'r' => Some(Side::Right),
            _ => None,
        }
    }
}

/// Descriptive data about a trial. Every field is optional except the mirroring flag.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Metadata {
    /// Subject code (for example `K5R`).
    pub subject: Option<String>,
    /// Activity (for example `level walking`, `squat`).
    pub activity: Option<String>,
    /// The knee the data were recorded on. Stays the recorded side after mirroring; see
    /// [`Metadata::mirrored_x`].
    pub side: Option<Side>,
    /// Body mass in kg.
    pub body_mass_kg: Option<f64>,
    /// True if the channels were mirrored x -> -x ([`Trial::mirrored_x`]) since they were
    /// recorded, so that a left knee's data are in the right-knee frame.
    pub mirrored_x: bool,
}

/// The twelve canonical channels: six joint coordinates and six load components.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CanonicalChannel {
    /// Flexion (+) / extension, deg.
    Fe,
    /// Adduction / abduction (varus-valgus) rotation, deg.
    Aa,
    /// Internal / external rotation, deg.
    Ie,
    /// Medio-lateral translation (+x lateral for a right knee), mm.
    Ml,
    /// Anterior-posterior translation (+y anterior), mm.
    Ap,
    /// Superior-inferior translation (+z superior), mm.
    Si,
    /// Force along x (medio-lateral), N.
    ForceMl,
    /// Force along y (anterior-posterior), N.
    ForceAp,
    /// Force along z (superior-inferior; negative in compression), N.
    ForceSi,
    /// Moment about x (flexion-extension), N*m.
    MomentFe,
    /// Moment about y (adduction-abduction), N*m.
    MomentAa,
    /// Moment about z (internal-external), N*m.
    MomentIe,
}

impl CanonicalChannel {
    /// All twelve, kinematics first, in the canonical CSV column order.
    pub const ALL: [CanonicalChannel; 12] = [
        Self::Fe,
        Self::Aa,
        Self::Ie,
        Self::Ml,
        Self::Ap,
        Self::Si,
        Self::ForceMl,
        Self::ForceAp,
        Self::ForceSi,
        Self::MomentFe,
        Self::MomentAa,
        Self::MomentIe,
    ];
    /// The six joint coordinates (three rotations in deg, three translations in mm).
    pub const KINEMATICS: [CanonicalChannel; 6] =
        [Self::Fe, Self::Aa, Self::Ie, Self::Ml, Self::Ap, Self::Si];
    /// The six load components (forces in N, moments in N*m).
    pub const LOADS: [CanonicalChannel; 6] = [
        Self::ForceMl,
        Self::ForceAp,
        Self::ForceSi,
        Self::MomentFe,
        Self::MomentAa,
        Self::MomentIe,
    ];

    /// The CSV header name, which carries the unit (`fe_deg`, `force_si_N`, `moment_ie_Nm`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Fe => "fe_deg",
            Self::Aa => "aa_deg",
            Self::Ie => "ie_deg",
            Self::Ml => "ml_mm",
            Self::Ap => "ap_mm",
            Self::Si => "si_mm",
            Self::ForceMl => "force_ml_N",
            Self::ForceAp => "force_ap_N",
            Self::ForceSi => "force_si_N",
            Self::MomentFe => "moment_fe_Nm",
            Self::MomentAa => "moment_aa_Nm",
            Self::MomentIe => "moment_ie_Nm",
        }
    }

    /// The unit: `deg`, `mm`, `N` or `Nm` (newton-metre).
    pub fn unit(self) -> &'static str {
        match self {
            Self::Fe | Self::Aa | Self::Ie => "deg",
            Self::Ml | Self::Ap | Self::Si => "mm",
            Self::ForceMl | Self::ForceAp | Self::ForceSi => "N",
            Self::MomentFe | Self::MomentAa | Self::MomentIe => "Nm",
        }
    }

    /// The channel with this CSV header name, if it is canonical.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// True if the component changes sign under the reflection x -> -x (see
    /// [`Trial::mirrored_x`]): `ml`, `aa`, `ie`, `force_ml`, `moment_aa`, `moment_ie`.
    pub fn is_odd_under_mirror_x(self) -> bool {
        matches!(
            self,
            Self::Ml | Self::Aa | Self::Ie | Self::ForceMl | Self::MomentAa | Self::MomentIe
        )
    }
}

/// Units recognised as a column-name suffix by [`unit_from_name`].
const KNOWN_UNITS: [&str; 16] = [
    "s", "ms", "Hz", "deg", "rad", "mm", "m", "mm2", "N", "Nm", "Nmm", "MPa", "kg", "pct", "BW",
    "1",
];

/// The unit carried by a column name's suffix after the last underscore (`ap_mm` -> `mm`,
/// `cop_ml_mm` -> `mm`), if that suffix is one of `s, ms, Hz, deg, rad, mm, m, mm2, N, Nm,
/// Nmm, MPa, kg, pct, BW, 1`; otherwise the empty string (unit unknown).
pub fn unit_from_name(name: &str) -> &str {
    match name.rsplit_once('_') {
        Some((_, suffix)) if KNOWN_UNITS.contains(&suffix) => suffix,
        _ => "",
    }
}

/// One named channel of a trial: samples on the trial's time base.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    name: String,
    unit: String,
    values: Vec<f64>,
}

impl Channel {
    /// The channel name (for canonical channels, the CSV header name).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The unit (`deg`, `mm`, `N`, `Nm`, ...; empty if unknown).
    pub fn unit(&self) -> &str {
        &self.unit
    }
    /// The samples, one per time-base entry; NaN marks a gap.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

/// A trial: a strictly increasing time base (s) and named channels of the same length.
///
/// Channels may contain NaN (gaps, such as telemetry samples between fluoroscopy frames); the
/// time base may not.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    time_s: Vec<f64>,
    channels: Vec<Channel>,
    /// Subject, activity, side, body mass and the mirroring flag.
    pub metadata: Metadata,
}

impl Trial {
    /// A trial with this time base (s) and no channels.
    ///
    /// # Errors
    /// [`DataError::InvalidInput`] if `time_s` is empty, has a non-finite entry or is not
    /// strictly increasing.
    pub fn new(time_s: Vec<f64>) -> Result<Self, DataError> {
        check_time_base(&time_s, Path::new(""), None)?;
        Ok(Self {
            time_s,
            channels: Vec::new(),
            metadata: Metadata::default(),
        })
    }

    /// Adds a channel and returns the trial (builder style); errors as [`Trial::push_channel`].
    pub fn with_channel(
        mut self,
        name: impl Into<String>,
        unit: impl Into<String>,
        values: Vec<f64>,
    ) -> Result<Self, DataError> {
        self.push_channel(name, unit, values)?;
        Ok(self)
    }

    /// Adds a canonical channel with its canonical name and unit.
    pub fn with_canonical(
        self,
        channel: CanonicalChannel,
        values: Vec<f64>,
    ) -> Result<Self, DataError> {
        self.with_channel(channel.name(), channel.unit(), values)
    }

    /// Adds a channel.
    ///
    /// # Errors
    /// [`DataError::LengthMismatch`] if `values` is not as long as the time base;
    /// [`DataError::DuplicateColumn`] if the name exists or is [`TIME_COLUMN`].
    pub fn push_channel(
        &mut self,
        name: impl Into<String>,
        unit: impl Into<String>,
        values: Vec<f64>,
    ) -> Result<(), DataError> {
        let name = name.into();
        if values.len() != self.time_s.len() {
            return Err(DataError::LengthMismatch {
                name,
                expected: self.time_s.len(),
                found: values.len(),
            });
        }
        let existing = if name == TIME_COLUMN {
            Some(0)
        } else {
            self.channels
                .iter()
                .position(|c| c.name == name)
                .map(|i| i + 1)
        };
        if let Some(first) = existing {
            return Err(DataError::DuplicateColumn {
                path: Default::default(),
                line: 0,
                name,
                first: first + 1,
                second: self.channels.len() + 2,
            });
        }
        self.channels.push(Channel {
            name,
            unit: unit.into(),
            values,
        });
        Ok(())
    }

    /// The time base, s.
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Always false: a trial has at least one sample. Present for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The channels, in insertion order.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The channel with this name.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The samples of the channel with this name.
    pub fn values(&self, name: &str) -> Option<&[f64]> {
        self.channel(name).map(Channel::values)
    }

    /// Mutable samples of the channel with this name (the length cannot change).
    pub fn values_mut(&mut self, name: &str) -> Option<&mut [f64]> {
        self.channels
            .iter_mut()
            .find(|c| c.name == name)
            .map(|c| c.values.as_mut_slice())
    }

    /// The samples of a canonical channel, if present.
    pub fn canonical(&self, channel: CanonicalChannel) -> Option<&[f64]> {
        self.values(channel.name())
    }

    /// The samples of the channel with this name, or [`DataError::MissingColumn`].
    pub fn require(&self, name: &str) -> Result<&[f64], DataError> {
        self.values(name).ok_or_else(|| DataError::MissingColumn {
            path: Default::default(),
            name: name.to_string(),
        })
    }

    /// The sampling rate in Hz if the time base is evenly spaced (every step within 1e-9
    /// relative of the mean step, which allows for decimal rounding of written times), else
    /// `None`. `None` for a single sample.
    pub fn sampling_rate_hz(&self) -> Option<f64> {
        let n = self.time_s.len();
        if n < 2 {
            return None;
        }
        let mean = (self.time_s[n - 1] - self.time_s[0]) / (n - 1) as f64;
        let even = self
            .time_s
            .windows(2)
            .all(|w| ((w[1] - w[0]) - mean).abs() <= 1e-9 * mean);
        even.then(|| 1.0 / mean)
    }

    /// The trial mirrored by the reflection x -> -x of the tibial frame, as used to bring a
    /// left knee into the right-knee frame (and back: mirroring twice is the identity).
    ///
    /// Derivation. Let M = diag(-1, 1, 1) be the reflection.
    /// - Translations are vectors, p' = M p: `ml_mm` changes sign, `ap_mm` and `si_mm` keep it.
    ///   This also holds for the Grood-Suntay components along the non-orthogonal JCS axes:
    ///   with the reflected frames R' = M R M, the femoral axis maps to e1' = -M e1 and the
    ///   tibial and floating axes to e3' = M e3, e2' = e3' x e1' = M e2, so
    ///   p' = M p = -q1 e1' + q2 e2' + q3 e3'.
    /// - Rotations are pseudo-vectors: a small rotation vector (or the rotation axis times the
    ///   angle) maps as w' = det(M) M w = -M w = (w_x, -w_y, -w_z). Flexion is about the x
    ///   (medio-lateral) axis and keeps its sign; adduction (about the floating, anterior axis,
    ///   y at zero flexion) and internal rotation (about the tibial long axis z) change sign.
    ///   With the Grood-Suntay sequence this holds at every pose, since the reflected pose's
    ///   rotation is M R M and each elementary rotation transforms as above.
    /// - Forces are vectors, f' = M f: `force_ml_N` changes sign.
    /// - Moments are pseudo-vectors (m = r x f, and (M r) x (M f) = det(M) M (r x f)), so
    ///   m' = -M m: `moment_fe_Nm` keeps its sign, `moment_aa_Nm` and `moment_ie_Nm` change it.
    ///
    /// Only the canonical channels are changed; other channels are copied unchanged (use
    /// [`Trial::mirrored_x_with`] to name further channels that change sign, such as
    /// `cop_ml_mm`). The side in the metadata stays the recorded side; the flag
    /// [`Metadata::mirrored_x`] is toggled.
    pub fn mirrored_x(&self) -> Trial {
        self.mirrored_x_with(&[])
    }

    /// Whether the trial is a left knee still in its recorded frame: one that must be mirrored
    /// ([`Trial::mirrored_x`]) into the right-knee frame of the models.
    pub fn is_unmirrored_left_knee(&self) -> bool {
        self.metadata.side == Some(Side::Left) && !self.metadata.mirrored_x
    }

    /// The trial in the right-knee frame: mirrored if [`Trial::is_unmirrored_left_knee`], else
    /// unchanged.
    pub fn to_right_knee_frame(&self) -> Trial {
        if self.is_unmirrored_left_knee() {
            self.mirrored_x()
        } else {
            self.clone()
        }
    }

    /// As [`Trial::mirrored_x`], and the channels named in `also_odd` change sign too (for
    /// x-components of non-canonical vectors, such as a centre of pressure `cop_ml_mm`).
    pub fn mirrored_x_with(&self, also_odd: &[&str]) -> Trial {
        let mut out = self.clone();
        for c in &mut out.channels {
            let odd = CanonicalChannel::from_name(&c.name)
                .is_some_and(CanonicalChannel::is_odd_under_mirror_x)
                || also_odd.contains(&c.name.as_str());
            if odd {
                c.values.iter_mut().for_each(|v| *v = -*v);
            }
        }
        out.metadata.mirrored_x = !out.metadata.mirrored_x;
        out
    }

    /// The samples with `start_s <= t <= end_s` (one cycle cut by time), as a new trial with the
    /// same channels and metadata. Times are kept as recorded (not shifted to start at zero).
    ///
    /// # Errors
    /// [`DataError::InvalidInput`] if the bounds are not finite, `start_s >= end_s`, or no
    /// sample lies in the range.
    pub fn cut(&self, start_s: f64, end_s: f64) -> Result<Trial, DataError> {
        if !(start_s.is_finite() && end_s.is_finite() && start_s < end_s) {
            return Err(DataError::InvalidInput(format!(
                "cut range [{start_s}, {end_s}] s must be finite with start < end"
            )));
        }
        let first = self.time_s.partition_point(|&t| t < start_s);
        let last = self.time_s.partition_point(|&t| t <= end_s);
        if first >= last {
            return Err(DataError::InvalidInput(format!(
                "cut range [{start_s}, {end_s}] s holds no sample (trial spans [{}, {}] s)",
                self.time_s[0],
                self.time_s[self.time_s.len() - 1]
            )));
        }
        Ok(Trial {
            time_s: self.time_s[first..last].to_vec(),
            channels: self
                .channels
                .iter()
                .map(|c| Channel {
                    name: c.name.clone(),
                    unit: c.unit.clone(),
                    values: c.values[first..last].to_vec(),
                })
                .collect(),
            metadata: self.metadata.clone(),
        })
    }

    /// As [`Trial::from_table`], with the 1-based file line of each row for messages.
    pub(crate) fn from_table_lines(
        table: &NumericTable,
        time_column: &str,
        source: &Path,
        lines: Option<&[u64]>,
    ) -> Result<Trial, DataError> {
        let time = table.require(time_column, source)?.to_vec();
        check_time_base(&time, source, lines.map(|l| (l, time_column)))?;
        let mut trial = Trial {
            time_s: time,
            channels: Vec::new(),
            metadata: Metadata::default(),
        };
        for (name, values) in table.iter().filter(|(n, _)| *n != time_column) {
            trial.channels.push(Channel {
                name: name.to_string(),
                unit: unit_from_name(name).to_string(),
                values: values.to_vec(),
            });
        }
        Ok(trial)
    }

    /// Replaces the time base and channel values (used by resampling), keeping names, units and
    /// metadata. The caller guarantees the lengths.
    pub(crate) fn with_samples(&self, time_s: Vec<f64>, values: Vec<Vec<f64>>) -> Trial {
        Trial {
            time_s,
            channels: self
                .channels
                .iter()
                .zip(values)
                .map(|(c, values)| Channel {
                    name: c.name.clone(),
                    unit: c.unit.clone(),
                    values,
                })
                .collect(),
            metadata: self.metadata.clone(),
        }
    }
}

/// Checks that a time base is non-empty, finite and strictly increasing. With `lines`, messages
/// give the file line of the offending row and the column name.
pub(crate) fn check_time_base(
    time: &[f64],
    path: &Path,
    lines: Option<(&[u64], &str)>,
) -> Result<(), DataError> {
    let at = |i: usize| match lines {
        Some((l, col)) => format!(
            "{}:{}: column `{col}`: ",
            path.display(),
            l.get(i).copied().unwrap_or(0)
        ),
        None if path.as_os_str().is_empty() => format!("time sample {}: ", i + 1),
        None => format!("{}: time sample {}: ", path.display(), i + 1),
    };
    if time.is_empty() {
        return Err(DataError::InvalidInput(format!(
            "{}: the time base is empty (a trial needs at least one sample)",
            path.display()
        )));
    }
    for (i, &t) in time.iter().enumerate() {
        if !t.is_finite() {
            return Err(DataError::InvalidInput(format!(
                "{}time {t} is not finite",
                at(i)
            )));
        }
        if i > 0 && t <= time[i - 1] {
            return Err(DataError::InvalidInput(format!(
                "{}time {t} s does not increase (previous sample {} s)",
                at(i),
                time[i - 1]
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "trial_tests.rs"]
mod tests;
