//! `arthro contact`: elastic-foundation contact of a femoral STL on an insert STL at one pose,
//! or along a trajectory of poses read from a CSV file (`--poses`).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use arthro_contact::nalgebra::{Point3, Vector3};
use arthro_contact::{
    ContactModel, ContactOptions, ContactResult, FemoralSurface, FreglyLaw, InsertLayer, LinearLaw,
    LogLaw, PressureLaw, Thickness,
};
use arthro_data::NumericTable;
use arthro_geometry::{JointCoordinates, LengthUnit, StlOptions, read_stl};

/// Arguments of `arthro contact`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Femoral component surface (STL, in the femoral frame).
    #[arg(long, value_name = "STL")]
    femur: PathBuf,
    /// Insert bearing surface (STL, in the tibial frame); its normals are oriented toward +z.
    #[arg(long, value_name = "STL")]
    insert: PathBuf,
    /// Length unit of both STL files: m or mm (required: OpenSim meshes are in metres, CAD
    /// exports usually in millimetres, and nothing guesses).
    #[arg(long, value_name = "m|mm")]
    units: String,
    /// Femoral pose relative to the tibia, Grood-Suntay: fe,aa,ie in degrees, ml,ap,si in mm;
    /// omitted keys are 0 (example: fe=10,si=19.6).
    #[arg(long, default_value = "", conflicts_with = "poses")]
    pose: String,
    /// Evaluate a trajectory instead of one pose: a CSV file with the columns `fe_deg aa_deg
    /// ie_deg ml_mm ap_mm si_mm` (Grood-Suntay, as in a trial CSV; other columns are ignored,
    /// `time_s` is copied). One output row per pose; the contact cache is carried from row to
    /// row, as along a simulated trial.
    #[arg(long, value_name = "POSES.csv")]
    poses: Option<PathBuf>,
    /// With --poses: the output CSV (written atomically); default: standard output.
    #[arg(
        short = 'o',
        long = "output",
        value_name = "OUT.csv",
        requires = "poses"
    )]
    output: Option<PathBuf>,
    /// With one pose: also write the pressure map for ParaView: `MAP.vtp` (VTK XML PolyData of
    /// the insert, tibial frame, mm, with the cell data `pressure_MPa`, `depth_mm` and
    /// `in_window` per insert triangle) and `MAP_femur.vtp` (the femur placed at the pose).
    #[arg(long, value_name = "MAP.vtp", conflicts_with = "poses")]
    vtp: Option<PathBuf>,
    /// With one pose: also draw the pressure map as an SVG figure: the insert seen from above
    /// (tibial x-y plane, mm), each triangle coloured by its pressure (viridis, grey out of
    /// contact), the outline, the centre of pressure as a red cross, a colour bar in MPa.
    #[arg(long, value_name = "MAP.svg", conflicts_with = "poses")]
    svg: Option<PathBuf>,
    /// Pressure law: linear (K d / h), fregly (Fregly 2008 UHMWPE; ignores --modulus) or log
    /// (-K ln(1 - d / h)).
    #[arg(long, value_enum, default_value = "linear")]
    law: LawArg,
    /// Young's modulus of the insert (MPa).
    #[arg(long, default_value_t = 463.0)]
    modulus: f64,
    /// Poisson ratio of the insert.
    #[arg(long, default_value_t = 0.46)]
    poisson: f64,
    /// Layer thickness (mm).
    #[arg(long, default_value_t = 6.0)]
    thickness: f64,
    /// Half-width of the search window along each insert normal (mm); must exceed the deepest
    /// interpenetration.
    #[arg(long, default_value_t = 3.0)]
    window: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Accept meshes whose largest bounding-box extent lies outside 5 mm - 0.5 m (by default
    /// such a size means the wrong --units and is refused).
    #[arg(long)]
    allow_any_size: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum LawArg {
    Linear,
    Fregly,
    Log,
}

/// Parses `fe=0,aa=0,ie=0,ml=0,ap=0,si=0` (degrees, mm); missing keys are 0.
fn parse_pose(s: &str) -> anyhow::Result<JointCoordinates> {
    let mut v = [0.0f64; 6];
    let mut seen = [false; 6];
    let keys = ["fe", "aa", "ie", "ml", "ap", "si"];
    if s.trim().is_empty() {
        return Ok(JointCoordinates::from_degrees_mm(
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ));
    }
    for (n, part) in s.split(',').map(str::trim).enumerate() {
        if part.is_empty() {
            bail!(
                "pose entry {} of {s:?} is empty; give key=value entries separated by single commas",
                n + 1
            );
        }
        let (k, x) = part
            .split_once('=')
            .with_context(|| format!("pose entry {part:?} is not key=value"))?;
        let k = k.trim().to_ascii_lowercase();
        let i = keys
            .iter()
            .position(|&name| name == k)
            .with_context(|| format!("unknown pose key {k:?}; use fe, aa, ie, ml, ap, si"))?;
        if std::mem::replace(&mut seen[i], true) {
            bail!("pose key {k} is given twice in {s:?}; give each key once");
        }
        v[i] = x
            .trim()
            .parse()
            .with_context(|| format!("pose value {x:?} of {k} is not a number"))?;
        if !v[i].is_finite() {
            bail!("pose value of {k} is not finite");
        }
    }
    Ok(JointCoordinates::from_degrees_mm(
        v[0], v[1], v[2], v[3], v[4], v[5],
    ))
}

/// Runs `arthro contact`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let unit: LengthUnit = args.units.parse()?;
    let job = match &args.poses {
        Some(path) => {
            if let Some(out) = &args.output {
                super::input::check_output(out, &[path, &args.femur, &args.insert])?;
            }
            Job::Trajectory {
                poses: read_poses(path)?,
                output: args.output.clone(),
            }
        }
        None => {
            if let Some(svg) = &args.svg {
                super::input::check_output(svg, &[&args.femur, &args.insert])?;
            }
            if let Some(map) = &args.vtp {
                let femur_map = super::pressure_map::femur_path(map);
                super::input::check_output(map, &[&args.femur, &args.insert])?;
                super::input::check_output(&femur_map, &[&args.femur, &args.insert, map])?;
            }
            Job::Pose(parse_pose(&args.pose)?)
        }
    };
    let opts = StlOptions::new(unit);
    let (femur, _) = read_stl(&args.femur, &opts)
        .with_context(|| format!("reading the femur {}", args.femur.display()))?;
    let (insert, _) = read_stl(&args.insert, &opts)
        .with_context(|| format!("reading the insert {}", args.insert.display()))?;
    super::input::check_mesh_size(&femur, unit, &args.femur, args.allow_any_size)?;
    super::input::check_mesh_size(&insert, unit, &args.insert, args.allow_any_size)?;
    let mut layer = InsertLayer::new(&insert, Thickness::Uniform(args.thickness))
        .with_context(|| format!("insert {}", args.insert.display()))?;
    let o = layer.orient_toward(&Vector3::z());
    if o.conflicts > 0 {
        bail!(
            "insert {}: the winding cannot be made consistent across {} shared edge(s) (a non-orientable surface); repair the mesh",
            args.insert.display(),
            o.conflicts
        );
    }
    if o.rewound > 0 {
        eprintln!(
            "arthro: note: {} insert triangle(s) were wound against their neighbours; turned to agree with them",
            o.rewound
        );
    }
    if o.flipped > o.rewound {
        eprintln!("arthro: note: insert normals pointed down; flipped toward +z (the femur)");
    }
    let surface =
        FemoralSurface::new(&femur).with_context(|| format!("femur {}", args.femur.display()))?;
    let options = ContactOptions {
        window: args.window,
        ..ContactOptions::default()
    };
    let out = Output {
        json: args.json,
        svg: args.svg.as_deref().map(|path| (path, &insert)),
        map: args.vtp.as_deref().map(|path| MapRequest {
            path,
            insert: &insert,
            femur: &femur,
            window: args.window,
        }),
    };
    match args.law {
        LawArg::Linear => {
            let law = LinearLaw::new(args.modulus, args.poisson)?;
            report(
                ContactModel::new(layer, surface, law).with_options(options)?,
                &job,
                &out,
            )
        }
        LawArg::Log => {
            let law = LogLaw::new(args.modulus, args.poisson)?;
            report(
                ContactModel::new(layer, surface, law).with_options(options)?,
                &job,
                &out,
            )
        }
        LawArg::Fregly => {
            let (eps0, p0, n, _) = FreglyLaw::default().parameters();
            let law = FreglyLaw::new(eps0, p0, n, args.poisson)?;
            report(
                ContactModel::new(layer, surface, law).with_options(options)?,
                &job,
                &out,
            )
        }
    }
}

/// How to report: JSON or a table, and the pressure map of one pose when asked.
struct Output<'a> {
    json: bool,
    /// `--svg`: where to draw, and the insert as read.
    svg: Option<(&'a Path, &'a arthro_geometry::TriMesh)>,
    map: Option<MapRequest<'a>>,
}

/// `--vtp`: where to write, the meshes as read, and the search window (mm).
struct MapRequest<'a> {
    path: &'a Path,
    insert: &'a arthro_geometry::TriMesh,
    femur: &'a arthro_geometry::TriMesh,
    window: f64,
}

/// What to evaluate: one pose (printed), or a trajectory (a CSV table).
enum Job {
    Pose(JointCoordinates),
    Trajectory {
        poses: Poses,
        output: Option<PathBuf>,
    },
}

/// The poses of a `--poses` file.
struct Poses {
    path: PathBuf,
    /// `time_s`, when the file has it.
    time_s: Option<Vec<f64>>,
    coordinates: Vec<JointCoordinates>,
}

/// The pose columns of a `--poses` file, in `JointCoordinates::from_degrees_mm`'s order.
const POSE_COLUMNS: [&str; 6] = ["fe_deg", "aa_deg", "ie_deg", "ml_mm", "ap_mm", "si_mm"];

fn read_poses(path: &Path) -> anyhow::Result<Poses> {
    let table = NumericTable::read_csv(path)?;
    let columns = POSE_COLUMNS
        .iter()
        .map(|name| {
            table.column(name).with_context(|| {
                format!(
                    "{}: no `{name}` column; a poses file needs the columns {} (degrees, mm; other columns are ignored)",
                    path.display(),
                    POSE_COLUMNS.join(" ")
                )
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if table.is_empty() {
        bail!("{}: the poses file has no data rows", path.display());
    }
    let mut coordinates = Vec::with_capacity(table.len());
    for row in 0..table.len() {
        let v: Vec<f64> = columns.iter().map(|c| c[row]).collect();
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            bail!(
                "{}: data row {}: `{}` is not a finite number",
                path.display(),
                row + 1,
                POSE_COLUMNS[k]
            );
        }
        coordinates.push(JointCoordinates::from_degrees_mm(
            v[0], v[1], v[2], v[3], v[4], v[5],
        ));
    }
    Ok(Poses {
        path: path.to_path_buf(),
        time_s: table.column("time_s").map(<[f64]>::to_vec),
        coordinates,
    })
}

fn report<L: PressureLaw>(model: ContactModel<L>, job: &Job, out: &Output) -> anyhow::Result<()> {
    match job {
        Job::Pose(q) => {
            let pose = q.to_pose();
            let r = model.evaluate(&pose, &mut model.new_cache())?;
            check(&r)?;
            if let Some(m) = &out.map {
                super::pressure_map::write_pressure_map(
                    m.path, m.insert, m.femur, &pose, &r, m.window,
                )?;
            }
            if let Some((path, insert)) = out.svg {
                super::pressure_map::write_pressure_svg(path, insert, &r)?;
            }
            if out.json {
                println!("{}", serde_json::to_string_pretty(&to_json(&r))?);
            } else {
                print_table(&r);
            }
        }
        Job::Trajectory { poses, output } => {
            let table = trajectory(&model, poses)?;
            match output {
                Some(path) => table.write_csv_atomic(path)?,
                None => table.write_csv_to(std::io::stdout().lock())?,
            }
        }
    }
    Ok(())
}

/// The output columns of `--poses`, after `time_s` when the input has it: forces in N and
/// moments in N*m on the insert in the tibial frame, centres of pressure in mm (NaN where
/// there is no contact), area in mm^2, peak pressure in MPa.
const TRAJECTORY_COLUMNS: [&str; 13] = [
    "force_x_N",
    "force_y_N",
    "force_z_N",
    "moment_x_Nm",
    "moment_y_Nm",
    "moment_z_Nm",
    "cop_x_mm",
    "cop_y_mm",
    "cop_z_mm",
    "area_mm2",
    "peak_pressure_MPa",
    "active_elements",
    "energy_mJ",
];

/// Evaluates every pose of `poses` with one cache carried along (the trajectory's warm start).
fn trajectory<L: PressureLaw>(
    model: &ContactModel<L>,
    poses: &Poses,
) -> anyhow::Result<NumericTable> {
    let mut cache = model.new_cache();
    let mut rows: Vec<[f64; TRAJECTORY_COLUMNS.len()]> =
        Vec::with_capacity(poses.coordinates.len());
    for (row, q) in poses.coordinates.iter().enumerate() {
        let r = model
            .evaluate(&q.to_pose(), &mut cache)
            .with_context(|| format!("{}: data row {}", poses.path.display(), row + 1))?;
        check(&r).with_context(|| format!("{}: data row {}", poses.path.display(), row + 1))?;
        let f = r.wrench.force;
        let m = r.wrench.moment / 1000.0;
        let cop = r.total.cop.map_or([f64::NAN; 3], |p| [p.x, p.y, p.z]);
        rows.push([
            f.x,
            f.y,
            f.z,
            m.x,
            m.y,
            m.z,
            cop[0],
            cop[1],
            cop[2],
            r.total.area,
            r.total.peak_pressure,
            r.total.active_elements as f64,
            r.energy,
        ]);
    }
    let mut table = NumericTable::default();
    if let Some(t) = &poses.time_s {
        table.push_column("time_s", t.clone())?;
    }
    for (k, name) in TRAJECTORY_COLUMNS.iter().enumerate() {
        table.push_column(*name, rows.iter().map(|r| r[k]).collect())?;
    }
    Ok(table)
}

/// Refuses a result that overflowed or had elements the law could not evaluate.
fn check(r: &ContactResult) -> anyhow::Result<()> {
    let finite = r
        .wrench
        .force
        .iter()
        .chain(r.wrench.moment.iter())
        .all(|x| x.is_finite())
        && r.total.peak_pressure.is_finite()
        && r.energy.is_finite();
    if !finite {
        bail!(
            "the contact force or pressure overflows to a non-finite value (force {:?} N, peak {} MPa): --modulus, --thickness or --window are out of any physical range",
            r.wrench.force.as_slice(),
            r.total.peak_pressure
        );
    }
    if let Some(f) = r.failures.first() {
        bail!(
            "{} insert elements could not be evaluated (first: element {}: {}); reduce the interpenetration",
            r.failures.len(),
            f.element,
            f.error
        );
    }
    Ok(())
}

fn vec3(v: &Vector3<f64>) -> serde_json::Value {
    serde_json::json!([v.x, v.y, v.z])
}

fn point(p: &Option<Point3<f64>>) -> serde_json::Value {
    match p {
        Some(p) => vec3(&p.coords),
        None => serde_json::Value::Null,
    }
}

fn to_json(r: &ContactResult) -> serde_json::Value {
    serde_json::json!({
        "force_N": vec3(&r.wrench.force),
        "moment_Nm": vec3(&(r.wrench.moment / 1000.0)),
        "cop_mm": point(&r.total.cop),
        "cop_medial_mm": point(&r.medial.cop),
        "cop_lateral_mm": point(&r.lateral.cop),
        "force_medial_N": vec3(&r.medial.force),
        "force_lateral_N": vec3(&r.lateral.force),
        "area_mm2": r.total.area,
        "area_medial_mm2": r.medial.area,
        "area_lateral_mm2": r.lateral.area,
        "peak_pressure_MPa": r.total.peak_pressure,
        "active_elements": r.total.active_elements,
    })
}

fn print_table(r: &ContactResult) {
    let fmt = |p: &Option<Point3<f64>>| {
        p.map(|p| format!("{:9.3} {:9.3} {:9.3}", p.x, p.y, p.z))
            .unwrap_or_else(|| "        -         -         -".into())
    };
    let m = r.wrench.moment / 1000.0;
    println!("quantity            x         y         z");
    println!(
        "force_N     {:9.3} {:9.3} {:9.3}",
        r.wrench.force.x, r.wrench.force.y, r.wrench.force.z
    );
    println!("moment_Nm   {:9.4} {:9.4} {:9.4}", m.x, m.y, m.z);
    println!("cop_mm      {}", fmt(&r.total.cop));
    for (name, c) in [("medial", &r.medial), ("lateral", &r.lateral)] {
        println!(
            "{name:<8} axial {:.2} N, area {:.2} mm2, peak {:.3} MPa, CoP {}",
            c.axial_force(),
            c.area,
            c.peak_pressure,
            fmt(&c.cop)
        );
    }
    println!(
        "total    axial {:.2} N, area {:.2} mm2, peak {:.3} MPa, {} active elements",
        r.total.axial_force(),
        r.total.area,
        r.total.peak_pressure,
        r.total.active_elements
    );
}
