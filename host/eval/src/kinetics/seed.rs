//! What `eval kinetics` compares, by name: the joints' reaction components, the joint angles,
//! the seed's table order and its IMC-PGRF figures for each.

use crate::grf::component::seed_figures;

/// The seed's IMC-PGRF figures (Karatsidis et al., Tables 2 and 3): ρ and RMSD.
pub(crate) fn seed(name: &str) -> Option<(f64, f64)> {
    Some(match name {
        "ankle_force_ap" => (0.84, 22.2),
        "ankle_force_ml" => (0.93, 24.3),
        "ankle_force_pd" => (0.93, 88.5),
        "ankle_moment_eversion" => (0.76, 0.6),
        "ankle_moment_plantar_flexion" => (0.93, 1.6),
        "ankle_moment_axial" => (0.67, 0.5),
        "knee_force_ap" => (0.82, 30.6),
        "knee_force_ml" => (0.91, 12.0),
        "knee_force_pd" => (0.90, 63.1),
        "knee_moment_abduction" => (0.81, 1.1),
        "knee_moment_flexion" => (0.58, 1.9),
        "knee_moment_axial" => (0.73, 0.3),
        "hip_force_ap" => (0.71, 17.6),
        "hip_force_ml" => (0.73, 27.0),
        "hip_force_pd" => (0.78, 102.8),
        "hip_moment_abduction" => (0.83, 1.4),
        "hip_moment_flexion" => (0.92, 2.2),
        "hip_moment_external_rotation" => (0.50, 0.5),
        "subtalar_eversion" => (0.81, 9.7),
        "ankle_flexion" => (0.95, 4.1),
        "knee_flexion" => (0.99, 4.4),
        "hip_abduction" => (0.91, 4.1),
        "hip_rotation" => (0.68, 6.5),
        "hip_flexion" => (0.99, 5.7),
        other => return seed_figures(other),
    })
}

/// Joint components: (joint, force names [AP, PD, ML] in frame-axis order X, Y, Z; moment names
/// about X, Y, Z).
pub(crate) const JOINTS: [(&str, [&str; 3], [&str; 3]); 3] = [
    (
        "ankle",
        ["ankle_force_ap", "ankle_force_pd", "ankle_force_ml"],
        [
            "ankle_moment_eversion",
            "ankle_moment_axial",
            "ankle_moment_plantar_flexion",
        ],
    ),
    (
        "knee",
        ["knee_force_ap", "knee_force_pd", "knee_force_ml"],
        [
            "knee_moment_abduction",
            "knee_moment_axial",
            "knee_moment_flexion",
        ],
    ),
    (
        "hip",
        ["hip_force_ap", "hip_force_pd", "hip_force_ml"],
        [
            "hip_moment_abduction",
            "hip_moment_external_rotation",
            "hip_moment_flexion",
        ],
    ),
];

/// The seed's table order for the joint rows.
pub(crate) fn joint_order() -> Vec<&'static str> {
    let mut v = Vec::new();
    for (_, f, m) in JOINTS {
        v.extend([f[0], f[2], f[1]]);
        v.extend([m[0], m[2], m[1]]);
    }
    v
}

/// Joint angles: (report name, coordinate base name, sign).
pub(crate) const ANGLES: [(&str, &str, f64); 6] = [
    ("subtalar_eversion", "subtalar_angle", -1.0),
    ("ankle_flexion", "ankle_angle", 1.0),
    ("knee_flexion", "knee_angle", -1.0),
    ("hip_abduction", "hip_adduction", -1.0),
    ("hip_rotation", "hip_rotation", 1.0),
    ("hip_flexion", "hip_flexion", 1.0),
];
