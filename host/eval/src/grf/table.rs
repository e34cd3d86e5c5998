//! The seed's table as text: one row per component (ρ, RMSD, rRMSD, magnitude and phase
//! errors) beside the seed's figures. The row and cell formats are shared with `eval kinetics`.

use super::component::{Component, GrfReport};

/// One row of the seed's table, the component's name in a column `name_width` wide.
pub fn component_row(c: &Component, name_width: usize) -> String {
    let a = &c.agreement;
    let seed = c
        .seed
        .map(|(rho, rmsd)| format!("{rho:.2} / {rmsd:.1}"))
        .unwrap_or_default();
    format!(
        "{:<name_width$} {:>7} {:>6.2} {:<6} {:>5} {:>8} {:>8}   {:>13}\n",
        c.name,
        cell(a.rho, 3),
        a.rmsd,
        c.unit,
        cell(a.rrmsd, 1),
        cell(a.magnitude, 1),
        cell(a.phase, 1),
        seed
    )
}

/// A table cell: `decimals` places, or `n/a` where the figure is undefined (ρ or a relative
/// error of constant curves, such as a force a planar model cannot produce or a coordinate
/// both motions hold).
pub fn cell(x: f64, decimals: usize) -> String {
    if x.is_finite() {
        format!("{x:.decimals$}")
    } else {
        "n/a".to_string()
    }
}

/// The seed's table layout, stride beside the seed.
pub fn table(r: &GrfReport) -> String {
    let mut s = format!(
        "trial {} ({:.2} m, {:.1} kg), {} full stances; IMC-driven, GRF&M predicted on the hub\n",
        r.trial, r.height_m, r.mass_kg, r.stances
    );
    s += &format!(
        "{:<16} {:>7} {:>9} {:>8} {:>8} {:>8}   {:>13}\n",
        "component", "ρ", "RMSD", "rRMSD %", "M %", "P %", "seed ρ / RMSD"
    );
    for c in &r.components {
        s += &component_row(c, 16);
    }
    s
}
