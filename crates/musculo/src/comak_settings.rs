//! OpenSim-JAM's `COMAKTool` settings file (`comak_settings.xml`), so that a COMAK setup runs
//! unchanged: the model, coordinates and external loads files, the results directory and
//! prefix, the time window and step, the low-pass frequency, the prescribed, primary and
//! secondary coordinates (with their `comak_damping` and `max_change`), the settle simulation's
//! parameters, the iteration limits and the cost function parameters with their weights.
//!
//! Relative paths are resolved against the settings file's folder, as OpenSim-JAM does.
//! Defaults are those the file's own comments state (OpenSim-JAM's `constructProperties`).
//! Errors name the file, the element and its line.
//!
//! ```
//! use arthro_musculo::comak_settings::ComakSettings;
//! let xml = r#"<OpenSimDocument Version="40000"><COMAKTool>
//!   <model_file>../model.osim</model_file>
//!   <coordinates_file>ik.mot</coordinates_file>
//!   <start_time>1.2</start_time><stop_time>1.3</stop_time>
//!   <primary_coordinates>/jointset/knee_r/knee_flex_r</primary_coordinates>
//! </COMAKTool></OpenSimDocument>"#;
//! let s = ComakSettings::parse(xml, std::path::Path::new("/setup/comak.xml"))?;
//! assert_eq!(s.model_file, std::path::Path::new("/setup/../model.osim"));
//! assert_eq!(s.primary_coordinates, ["knee_flex_r"]);
//! assert_eq!(s.max_iterations, 25);
//! assert_eq!(s.time_step, None); // -1: the coordinates file's own step
//! # Ok::<(), arthro_musculo::MusculoError>(())
//! ```

use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use crate::error::{MusculoError, Result};
use crate::function::Function;
use crate::osim::xml::{Ctx, child, elements, objects, read_function};

/// One `COMAKSecondaryCoordinate`.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondaryCoordinate {
    /// The object's name.
    pub name: String,
    /// The coordinate's path as written (`/jointset/knee_r/knee_add_r`).
    pub path: String,
    /// The coordinate's name (the path's last element).
    pub coordinate: String,
    /// `comak_damping`: the weight of the frame-to-frame change penalty (default 1).
    pub comak_damping: f64,
    /// `max_change`: the bound on the frame-to-frame change (rad or m; default 0.05).
    pub max_change: f64,
}

/// One `COMAKCostFunctionParameter`.
#[derive(Debug, Clone, PartialEq)]
pub struct CostParameter {
    /// The object's name.
    pub name: String,
    /// The actuator's path as written.
    pub actuator: String,
    /// Its weight over time (default `Constant(1)`).
    pub weight: Function,
    /// The desired activation over time (default `Constant(0)`).
    pub desired_activation: Function,
}

/// The settle simulation at the start (`settle_*`).
#[derive(Debug, Clone, PartialEq)]
pub struct SettleSettings {
    /// `settle_secondary_coordinates_at_start` (default true).
    pub at_start: bool,
    /// `settle_threshold`: the secondary change that counts as settled (default 1e-5).
    pub threshold: f64,
    /// `settle_accuracy`: integrator accuracy (default 1e-6).
    pub accuracy: f64,
    /// `settle_internal_step_limit`; `None` for OpenSim-JAM's -1 (no limit).
    pub internal_step_limit: Option<u64>,
    /// `print_settle_sim_results` (default false).
    pub print_results: bool,
    /// `settle_sim_results_directory`, resolved (`None` when empty).
    pub results_directory: Option<PathBuf>,
    /// `settle_sim_results_prefix`.
    pub results_prefix: String,
}

/// A `COMAKTool` settings file.
#[derive(Debug, Clone, PartialEq)]
pub struct ComakSettings {
    /// The settings file.
    pub file: PathBuf,
    /// `model_file`, resolved.
    pub model_file: PathBuf,
    /// `coordinates_file`, resolved.
    pub coordinates_file: PathBuf,
    /// `external_loads_file`, resolved (`None` when empty).
    pub external_loads_file: Option<PathBuf>,
    /// `results_directory`, resolved.
    pub results_directory: PathBuf,
    /// `results_prefix`.
    pub results_prefix: String,
    /// `replace_force_set` (default false).
    pub replace_force_set: bool,
    /// `force_set_file`, resolved (`None` when empty).
    pub force_set_file: Option<PathBuf>,
    /// `start_time` (s).
    pub start_time: f64,
    /// `stop_time` (s).
    pub stop_time: f64,
    /// `time_step` (s); `None` for -1 (the coordinates file's step).
    pub time_step: Option<f64>,
    /// `lowpass_filter_frequency` (Hz); `None` for -1 (no filtering).
    pub lowpass_filter_frequency: Option<f64>,
    /// `print_processed_input_kinematics` (default false).
    pub print_processed_input_kinematics: bool,
    /// Names of the `prescribed_coordinates` (paths' last elements).
    pub prescribed_coordinates: Vec<String>,
    /// Names of the `primary_coordinates`.
    pub primary_coordinates: Vec<String>,
    /// The `COMAKSecondaryCoordinateSet`.
    pub secondary_coordinates: Vec<SecondaryCoordinate>,
    /// The settle simulation.
    pub settle: SettleSettings,
    /// `max_iterations` per frame (default 25).
    pub max_iterations: u32,
    /// `udot_tolerance` (default 1).
    pub udot_tolerance: f64,
    /// `udot_worse_case_tolerance` (default 50).
    pub udot_worse_case_tolerance: f64,
    /// `unit_udot_epsilon` (default 1e-8).
    pub unit_udot_epsilon: f64,
    /// `contact_energy_weight` (default 0).
    pub contact_energy_weight: f64,
    /// The `COMAKCostFunctionParameterSet`.
    pub cost_parameters: Vec<CostParameter>,
    /// `use_visualizer` (default false).
    pub use_visualizer: bool,
    /// `verbose` (default 0).
    pub verbose: i32,
    /// Elements of the `COMAKTool` this reader does not use (`AnalysisSet/...`, unknown
    /// properties), with their line: listed, not dropped silently.
    pub not_understood: Vec<(String, u32)>,
}

const KNOWN: &[&str] = &[
    "model_file",
    "coordinates_file",
    "external_loads_file",
    "results_directory",
    "results_prefix",
    "replace_force_set",
    "force_set_file",
    "start_time",
    "stop_time",
    "time_step",
    "lowpass_filter_frequency",
    "print_processed_input_kinematics",
    "prescribed_coordinates",
    "primary_coordinates",
    "COMAKSecondaryCoordinateSet",
    "settle_secondary_coordinates_at_start",
    "settle_threshold",
    "settle_accuracy",
    "settle_internal_step_limit",
    "print_settle_sim_results",
    "settle_sim_results_directory",
    "settle_sim_results_prefix",
    "max_iterations",
    "udot_tolerance",
    "udot_worse_case_tolerance",
    "unit_udot_epsilon",
    "contact_energy_weight",
    "COMAKCostFunctionParameterSet",
    "use_visualizer",
    "verbose",
    "AnalysisSet",
];

/// The last element of an OpenSim component path (`/jointset/knee_r/knee_flex_r` ->
/// `knee_flex_r`), trimmed.
fn last(path: &str) -> String {
    path.trim()
        .trim_end_matches('/')
        .rsplit('/')
        .next()
        .unwrap_or("")
        .to_string()
}

impl ComakSettings {
    /// Reads a settings file.
    ///
    /// # Errors
    /// [`MusculoError::Io`], [`MusculoError::Xml`]; [`MusculoError::Element`] naming the
    /// element and line for a missing required property (`model_file`, `coordinates_file`,
    /// `start_time`, `stop_time`) or a value that does not parse.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MusculoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses settings text; `file` is where it came from (relative paths are resolved
    /// against its folder).
    ///
    /// # Errors
    /// As [`ComakSettings::read`].
    pub fn parse(text: &str, file: &Path) -> Result<Self> {
        let doc = Document::parse(text).map_err(|e| MusculoError::Xml {
            path: file.to_path_buf(),
            line: e.pos().row,
            message: e.to_string(),
        })?;
        let ctx = Ctx::new(file, &doc);
        let root = doc.root_element();
        let tool = if root.tag_name().name() == "COMAKTool" {
            root
        } else {
            child(root, "COMAKTool").ok_or_else(|| ctx.err(root, "no <COMAKTool> element"))?
        };
        let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let text_of = |tag: &str| ctx.text(tool, tag).filter(|s| !s.is_empty());
        let resolve = |s: &str| dir.join(s);
        let required = |tag: &str| -> Result<PathBuf> {
            text_of(tag)
                .map(resolve)
                .ok_or_else(|| ctx.err(tool, format!("missing <{tag}>")))
        };
        let optional = |tag: &str| text_of(tag).map(resolve);
        let minus_one = |tag: &str| -> Result<Option<f64>> {
            let v = ctx.f64_or(tool, tag, -1.0)?;
            Ok((v != -1.0).then_some(v))
        };
        let int = |tag: &str, default: i64| -> Result<i64> {
            match child(tool, tag) {
                None => Ok(default),
                Some(c) => {
                    let t = c.text().unwrap_or("").trim();
                    t.parse::<i64>()
                        .map_err(|_| ctx.err(c, format!("`{t}` is not an integer")))
                }
            }
        };
        let names = |tag: &str| -> Vec<String> {
            text_of(tag)
                .map(|s| s.split_whitespace().map(last).collect())
                .unwrap_or_default()
        };

        let secondary_coordinates = match child(tool, "COMAKSecondaryCoordinateSet") {
            None => Vec::new(),
            Some(set) => objects(set)
                .map(|o| secondary(&ctx, o))
                .collect::<Result<Vec<_>>>()?,
        };
        let cost_parameters = match child(tool, "COMAKCostFunctionParameterSet") {
            None => Vec::new(),
            Some(set) => objects(set)
                .map(|o| cost(&ctx, o))
                .collect::<Result<Vec<_>>>()?,
        };
        let mut not_understood = Vec::new();
        for c in elements(tool) {
            let tag = c.tag_name().name();
            if !KNOWN.contains(&tag) {
                not_understood.push((tag.to_string(), ctx.line(c)));
            }
        }
        if let Some(set) = child(tool, "AnalysisSet") {
            for a in objects(set) {
                not_understood.push((format!("AnalysisSet/{}", a.tag_name().name()), ctx.line(a)));
            }
        }
        let step_limit = int("settle_internal_step_limit", -1)?;
        let max_iterations = int("max_iterations", 25)?;
        let max_iterations = u32::try_from(max_iterations).map_err(|_| {
            ctx.err(
                child(tool, "max_iterations").unwrap_or(tool),
                format!("{max_iterations} is not a number of iterations"),
            )
        })?;
        let s = Self {
            file: file.to_path_buf(),
            model_file: required("model_file")?,
            coordinates_file: required("coordinates_file")?,
            external_loads_file: optional("external_loads_file"),
            results_directory: optional("results_directory").unwrap_or_else(|| dir.clone()),
            results_prefix: text_of("results_prefix").unwrap_or("").to_string(),
            replace_force_set: ctx.bool_or(tool, "replace_force_set", false)?,
            force_set_file: optional("force_set_file"),
            start_time: ctx.f64_req(tool, "start_time")?,
            stop_time: ctx.f64_req(tool, "stop_time")?,
            time_step: minus_one("time_step")?,
            lowpass_filter_frequency: minus_one("lowpass_filter_frequency")?,
            print_processed_input_kinematics: ctx.bool_or(
                tool,
                "print_processed_input_kinematics",
                false,
            )?,
            prescribed_coordinates: names("prescribed_coordinates"),
            primary_coordinates: names("primary_coordinates"),
            secondary_coordinates,
            settle: SettleSettings {
                at_start: ctx.bool_or(tool, "settle_secondary_coordinates_at_start", true)?,
                threshold: ctx.f64_or(tool, "settle_threshold", 1e-5)?,
                accuracy: ctx.f64_or(tool, "settle_accuracy", 1e-6)?,
                internal_step_limit: u64::try_from(step_limit).ok(),
                print_results: ctx.bool_or(tool, "print_settle_sim_results", false)?,
                results_directory: optional("settle_sim_results_directory"),
                results_prefix: text_of("settle_sim_results_prefix")
                    .unwrap_or("")
                    .to_string(),
            },
            max_iterations,
            udot_tolerance: ctx.f64_or(tool, "udot_tolerance", 1.0)?,
            udot_worse_case_tolerance: ctx.f64_or(tool, "udot_worse_case_tolerance", 50.0)?,
            unit_udot_epsilon: ctx.f64_or(tool, "unit_udot_epsilon", 1e-8)?,
            contact_energy_weight: ctx.f64_or(tool, "contact_energy_weight", 0.0)?,
            cost_parameters,
            use_visualizer: ctx.bool_or(tool, "use_visualizer", false)?,
            verbose: i32::try_from(int("verbose", 0)?).unwrap_or(0),
            not_understood,
        };
        if s.stop_time < s.start_time {
            return Err(ctx.err(
                child(tool, "stop_time").unwrap_or(tool),
                format!(
                    "stop_time {} is before start_time {}",
                    s.stop_time, s.start_time
                ),
            ));
        }
        if let Some(dt) = s.time_step
            && !(dt > 0.0 && dt.is_finite())
        {
            return Err(ctx.err(
                child(tool, "time_step").unwrap_or(tool),
                format!("time_step {dt} must be > 0 (or -1 for the file's step)"),
            ));
        }
        Ok(s)
    }

    /// The secondary coordinate named `coordinate`, if listed.
    pub fn secondary(&self, coordinate: &str) -> Option<&SecondaryCoordinate> {
        self.secondary_coordinates
            .iter()
            .find(|c| c.coordinate == coordinate)
    }
}

fn secondary(ctx: &Ctx, o: Node) -> Result<SecondaryCoordinate> {
    let path = ctx
        .text(o, "coordinate")
        .filter(|s| !s.is_empty())
        .ok_or_else(|| ctx.err(o, "missing <coordinate>"))?
        .to_string();
    Ok(SecondaryCoordinate {
        name: o.attribute("name").unwrap_or("").trim().to_string(),
        coordinate: last(&path),
        path,
        comak_damping: ctx.f64_or(o, "comak_damping", 1.0)?,
        max_change: ctx.f64_or(o, "max_change", 0.05)?,
    })
}

fn function_or(ctx: &Ctx, o: Node, tag: &str, default: f64) -> Result<Function> {
    match child(o, tag).and_then(|c| elements(c).next()) {
        None => Ok(Function::Constant(default)),
        Some(f) => read_function(ctx, f),
    }
}

fn cost(ctx: &Ctx, o: Node) -> Result<CostParameter> {
    let actuator = ctx
        .text(o, "actuator")
        .filter(|s| !s.is_empty())
        .ok_or_else(|| ctx.err(o, "missing <actuator>"))?
        .to_string();
    Ok(CostParameter {
        name: o.attribute("name").unwrap_or("").trim().to_string(),
        actuator,
        weight: function_or(ctx, o, "weight", 1.0)?,
        desired_activation: function_or(ctx, o, "desired_activation", 0.0)?,
    })
}
