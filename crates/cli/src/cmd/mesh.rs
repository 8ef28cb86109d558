//! `arthro mesh`: generate parametric implant meshes, or report statistics of an STL mesh.

use std::path::PathBuf;

use anyhow::Context;
use arthro_geometry::implant::{Compartment, Implant, ImplantParams, ImplantPreset};
use arthro_geometry::{DefectPolicy, LengthUnit, MeshStats, StlOptions, read_stl, write_stl_to};

/// Arguments of `arthro mesh`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: MeshCommand,
}

#[derive(clap::Subcommand, Debug)]
enum MeshCommand {
    /// Write a parametric implant: femur.stl and insert.stl (mm), implant.json (parameters)
    /// and insert_elements.csv (per-triangle compartment and thickness).
    Implant(ImplantArgs),
    /// Print statistics of an STL mesh (binary or ASCII, detected from the content).
    Stats(StatsArgs),
}

#[derive(clap::Args, Debug)]
struct ImplantArgs {
    /// The design.
    #[arg(long, value_enum)]
    preset: PresetArg,
    /// Element size in mm for both surfaces (default: 0.5 femur, 0.9 insert).
    #[arg(long, value_name = "MM")]
    element_size: Option<f64>,
    /// Directory to write into (created if missing).
    #[arg(long, value_name = "DIR")]
    out_dir: PathBuf,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum PresetArg {
    /// CAMS-Knee Innex-like ultra-congruent.
    UltraCongruent,
    /// Grand-Challenge-like cruciate-retaining.
    CruciateRetaining,
}

#[derive(clap::Args, Debug)]
struct StatsArgs {
    /// The STL file.
    file: PathBuf,
    /// Length unit of the file's coordinates (OpenSim meshes are in metres).
    #[arg(long, value_enum)]
    units: UnitArg,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum UnitArg {
    /// Metres.
    M,
    /// Millimetres.
    Mm,
}

/// `implant.json`: the parameters (loadable as `ImplantParams`) plus what was generated.
#[derive(serde::Serialize)]
struct ImplantJson<'a> {
    #[serde(flatten)]
    params: &'a ImplantParams,
    units: &'static str,
    contact_height_mm: f64,
    femur_triangles: usize,
    insert_triangles: usize,
}

/// Runs `arthro mesh`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        MeshCommand::Implant(a) => implant(a),
        MeshCommand::Stats(a) => stats(a),
    }
}

fn implant(a: ImplantArgs) -> anyhow::Result<()> {
    let preset = match a.preset {
        PresetArg::UltraCongruent => ImplantPreset::UltraCongruent,
        PresetArg::CruciateRetaining => ImplantPreset::CruciateRetaining,
    };
    let mut params = preset.params();
    if let Some(h) = a.element_size {
        params = params.with_element_size(h);
    }
    let imp = Implant::build(params).with_context(|| format!("building {}", preset.name()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("creating {}", a.out_dir.display()))?;
    let femur = a.out_dir.join("femur.stl");
    let insert = a.out_dir.join("insert.stl");
    let mm = LengthUnit::Millimetre;
    arthro_data::write_atomic(&femur, |w| write_stl_to(w, imp.femur(), mm))?;
    arthro_data::write_atomic(&insert, |w| write_stl_to(w, imp.insert(), mm))?;
    let json = ImplantJson {
        params: imp.params(),
        units: "mm",
        contact_height_mm: imp.contact_height_mm(),
        femur_triangles: imp.femur().len(),
        insert_triangles: imp.insert().len(),
    };
    let json_path = a.out_dir.join("implant.json");
    let text = serde_json::to_string_pretty(&json)? + "\n";
    arthro_data::write_atomic(&json_path, |w| w.write_all(text.as_bytes()))?;
    let csv_path = a.out_dir.join("insert_elements.csv");
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["triangle", "compartment", "thickness_mm", "area_mm2"])?;
    for (t, (c, th)) in imp
        .insert_compartments()
        .iter()
        .zip(imp.insert_thickness_mm())
        .enumerate()
    {
        let c = match c {
            Compartment::Medial => "medial",
            Compartment::Lateral => "lateral",
        };
        w.write_record([
            t.to_string(),
            c.to_string(),
            th.to_string(),
            imp.insert().area(t).to_string(),
        ])?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    arthro_data::write_atomic(&csv_path, |w| w.write_all(&bytes))?;
    println!(
        "{}: femur {} triangles, insert {} triangles, contact height si = {} mm; wrote {}",
        preset.name(),
        imp.femur().len(),
        imp.insert().len(),
        imp.contact_height_mm(),
        a.out_dir.display()
    );
    Ok(())
}

fn stats(a: StatsArgs) -> anyhow::Result<()> {
    let unit = match a.units {
        UnitArg::M => LengthUnit::Metre,
        UnitArg::Mm => LengthUnit::Millimetre,
    };
    // Statistics report what a file holds: every defective triangle is skipped and counted.
    let options = StlOptions {
        defects: DefectPolicy::Skip,
        ..StlOptions::new(unit)
    };
    let (mesh, report) =
        read_stl(&a.file, &options).with_context(|| format!("reading {}", a.file.display()))?;
    let s = MeshStats::of_read(&mesh, &report)
        .with_context(|| format!("statistics of {}", a.file.display()))?;
    if a.json {
        println!("{}", serde_json::to_string(&s)?);
        return Ok(());
    }
    let v3 = |v: [f64; 3]| format!("({:.3}, {:.3}, {:.3})", v[0], v[1], v[2]);
    println!("file               {}", a.file.display());
    println!(
        "format             {:?}, coordinates in {}",
        report.format,
        unit.symbol()
    );
    println!("triangles          {}", s.triangles);
    println!("vertices           {}", s.vertices);
    println!("area_mm2           {:.3}", s.area_mm2);
    println!(
        "edge_mm            min {:.4}  mean {:.4}  max {:.4}",
        s.edge_min_mm, s.edge_mean_mm, s.edge_max_mm
    );
    println!("boundary_edges     {}", s.boundary_edges);
    println!(
        "skipped            {} degenerate, {} duplicate, {} non-finite (of {} in file)",
        report.degenerate_skipped,
        report.duplicate_skipped,
        report.non_finite_skipped,
        report.triangles_in_file
    );
    println!("bbox_min_mm        {}", v3(s.bbox_min_mm));
    println!("bbox_max_mm        {}", v3(s.bbox_max_mm));
    if report.normals_disagreeing > 0 {
        println!(
            "warning            {} stored facet normals point against the winding (winding used)",
            report.normals_disagreeing
        );
    }
    Ok(())
}
