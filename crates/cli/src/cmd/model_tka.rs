//! `arthro model tka`: the total-knee-replacement version of a native-knee model (arthro-musculo's
//! `tka`): CAMS-Knee Innex components, a dome patellar button, cruciates removed. Only wiring: the
//! placement rule, the edits and the gaps live in the library.

use std::path::PathBuf;

use anyhow::Context;
use arthro_musculo::read_model;
use arthro_musculo::tka::{
    ComponentPlacement, TkaImplant, TkaPlacement, build_tka_model, default_button,
};

/// Arguments of `arthro model tka`.
#[derive(clap::Args, Debug)]
pub struct TkaArgs {
    /// The native-knee OpenSim model (`lenhart2015.osim`: bodies `femur_distal_r`,
    /// `tibia_proximal_r`, `patella_r`; contacts `tf_contact`, `pf_contact`).
    #[arg(long, value_name = "M.osim")]
    pub model: PathBuf,
    /// Folder of the CAMS-Knee Innex surfaces: `femur_implant_Mplus_JWI_contact.stl`,
    /// `tibia_inlay_JWI_contact.stl` (metres) and OpenSim-JAM's `cams_Mplus_right_contact.osim`.
    #[arg(long, value_name = "DIR")]
    pub implant: PathBuf,
    /// Posterior tibial slope added to the default seat, degrees (posterior slope positive): the
    /// inlay rotates about its medio-lateral axis through its origin.
    #[arg(
        long = "slope-deg",
        value_name = "D",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub slope_deg: f64,
    /// Output folder: `<model>_tka.osim`, its three meshes and `placement.toml`.
    #[arg(short = 'o', long = "output", value_name = "OUT_DIR")]
    pub output: PathBuf,
}

/// Runs `arthro model tka`.
pub fn run(a: TkaArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.slope_deg.is_finite() && a.slope_deg.abs() < 45.0,
        "--slope-deg {}: give a finite slope below 45 deg",
        a.slope_deg
    );
    let native = read_model(&a.model)?;
    let implant = TkaImplant::read_dir(&a.implant, default_button())?;
    let placement =
        TkaPlacement::from_native(&native, &implant)?.with_tibial_slope(a.slope_deg.to_radians());
    let stem = a
        .model
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model");
    let name = format!("{stem}_tka.osim");
    let built = build_tka_model(&a.model, &implant, &placement, &a.output, &name)?;
    let toml_path = a.output.join("placement.toml");
    let text = placement.to_toml();
    arthro_data::write_atomic(&toml_path, |w| w.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", toml_path.display()))?;
    let b = implant.button.params();
    println!("wrote {}", built.osim.display());
    for m in &built.meshes {
        println!("  mesh {}", m.display());
    }
    println!(
        "placement (each mesh frame in its body; m, body-fixed x-y-z rad), also in {}:",
        toml_path.display()
    );
    let line = |what: &str, body: &str, p: &ComponentPlacement| {
        println!(
            "  {what:<18} in {body:<17} translation [{:+.5}, {:+.5}, {:+.5}] m  rotation [{:+.5}, {:+.5}, {:+.5}] rad",
            p.translation_m.x,
            p.translation_m.y,
            p.translation_m.z,
            p.rotation_rad.x,
            p.rotation_rad.y,
            p.rotation_rad.z
        );
    };
    line("femoral component", "femur_distal_r", &placement.femoral);
    line(
        "inlay (sloped)",
        "tibia_proximal_r",
        &placement.tibial_with_slope(),
    );
    line("patellar button", "patella_r", &placement.patellar);
    println!(
        "  tibial slope {:+.2} deg (posterior positive); button {} mm diameter, {} mm dome radius, {} mm thick",
        a.slope_deg, b.diameter_mm, b.dome_radius_mm, b.thickness_mm
    );
    let named = built
        .edits
        .removed
        .iter()
        .filter(|r| r.referred_to.is_none())
        .count();
    println!(
        "removed {named} cruciate bundles ({} components in all)",
        built.edits.removed.len()
    );
    let g = &built.gaps;
    let at = |x: f64, y: f64, z: f64| format!("({x:.1}, {y:.1}, {z:.1})");
    println!(
        "initial gaps at the model's default pose (negative: overlap), where smallest (mm, component frame):"
    );
    println!(
        "  medial         {:+.3} mm at inlay {}",
        g.medial_mm,
        at(g.medial_at_mm.x, g.medial_at_mm.y, g.medial_at_mm.z)
    );
    println!(
        "  lateral        {:+.3} mm at inlay {}",
        g.lateral_mm,
        at(g.lateral_at_mm.x, g.lateral_at_mm.y, g.lateral_at_mm.z)
    );
    println!(
        "  patellofemoral {:+.3} mm at button {}",
        g.patellofemoral_mm,
        at(
            g.patellofemoral_at_mm.x,
            g.patellofemoral_at_mm.y,
            g.patellofemoral_at_mm.z
        )
    );
    // The written model must read back.
    let back = read_model(&built.osim)
        .with_context(|| format!("reading back {}", built.osim.display()))?;
    anyhow::ensure!(
        back.contacts.len() == native.contacts.len(),
        "{}: the contacts did not survive the write",
        built.osim.display()
    );
    Ok(())
}
