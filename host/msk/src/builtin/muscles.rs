//! The built-in model's muscles (right leg; the left is its mirror image, z → −z).
//!
//! Paths: origin, via points, insertion, in metres for the reference body (1.80 m, from height
//! alone; see [`super::segments::Dims::reference`]) and scaled per segment with the subject's
//! dimension over the reference's (pelvis: pelvis width; femur: thigh length; tibia: shank length;
//! foot and toes: foot length along x and z, ankle height along y) — i.e. fractions of segment
//! dimensions. Frames: pelvis points relative to the right hip centre; femur from the hip centre;
//! tibia from the centre of the plateau (knee centre R above it); foot and toe points relative to
//! the ankle centre in the neutral foot. Attachment sites follow the standard anatomical
//! descriptions of origin and insertion (Gray's Anatomy, 41st ed., 2016) placed by the project
//! on the segment frames with the landmark positions of Bell et al. (1990, hip centre to ASIS) and
//! the segment lengths of Winter (2009); via points keep paths off bone where a straight line
//! would cut through it: the iliopsoas over the pelvic brim and in front of the femoral head,
//! gluteus maximus behind the hip, the hamstrings' and gracilis' and sartorius' pes anserinus
//! behind the medial condyle, the gastrocnemii behind the tibial condyles, the long flexors and
//! peronei behind the malleoli and the extensors under the extensor retinaculum. The
//! quadriceps run over the trochlea to a patella that moves with the knee angle
//! ([`super::segments::patella_in_tibia`]).
//!
//! Strength `F0 = PCSA × σ`, σ = 61 N/cm² (Arnold, Ward, Lieber & Delp 2010, *Ann. Biomed.
//! Eng.* 38:269–279), PCSA from Ward, Eng, Smallwood & Lieber (2009, *Clin. Orthop. Relat. Res.*
//! 467:1074–1082, Table 1, 21 specimens) for the muscles they measured, and from Parvaresh,
//! Chang, Patel, Lieber, Ball & Ward (2019, *BMC Musculoskelet. Disord.* 20:611, Table 1, same
//! methods) for gluteus minimus, pectineus, piriformis, the gemelli, obturator internus and
//! externus; tensor fasciae latae's is an estimate (see its entry). Muscles modelled as several
//! paths share their PCSA equally. PCSA is scaled with body mass (whole-body muscle volume
//! ∝ height × mass, Handsfield et al. 2014, *J. Biomech.* 47:631–638, and fibre length ∝ height),
//! relative to the 75 kg of Arnold et al.'s model. Optimal fibre lengths (Ward et al. 2009) are
//! scaled with height; they and the tendon slack lengths only matter to OpenSim's muscle
//! physiology, not to stride's recruitment.

/// The segment a path point is fixed to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seg {
    Pelvis,
    Femur,
    /// A femoral via point in the path only with the hip extended (hip flexion ≤ 0, an OpenSim
    /// ConditionalPathPoint): the iliopsoas tendon wraps over the femoral head in extension; in
    /// flexion it leaves it, and a fixed point would turn the muscle into an extensor.
    FemurInHipExtension,
    Tibia,
    Foot,
    Toes,
    /// The moving patella point (location computed from the knee angle).
    Patella,
}

/// One muscle path.
pub struct MuscleDef {
    /// gait2392's name for the same path, without the side suffix.
    pub name: &'static str,
    /// cm², for the whole path.
    pub pcsa: f64,
    /// Optimal fibre length, cm (reference body).
    pub fibre: f64,
    /// Pennation at optimal fibre length, degrees.
    pub pennation: f64,
    pub points: &'static [(Seg, [f64; 3])],
}

use Seg::*;

const GT: [f64; 3] = [-0.01, -0.005, 0.06];
const LESSER_TROCHANTER: [f64; 3] = [-0.01, -0.06, 0.015];
const PELVIC_BRIM: [f64; 3] = [0.035, 0.005, -0.005];
const FEMORAL_HEAD_FRONT: [f64; 3] = [0.015, -0.025, 0.005];
const ISCHIAL_TUBEROSITY: [f64; 3] = [-0.052, -0.072, -0.003];
const TROCHLEA: [f64; 3] = [0.045, -0.42, 0.0];
const TUBEROSITY: [f64; 3] = super::segments::TUBEROSITY;
const FIBULAR_HEAD: [f64; 3] = [-0.01, -0.04, 0.045];
const PES_ANSERINUS: [f64; 3] = [0.008, -0.062, -0.022];
const CALCANEUS: [f64; 3] = [-0.05, -0.035, 0.0];

/// Ward et al. (2009) Table 1 PCSA, cm², and fibre length, cm.
#[rustfmt::skip]
pub const MUSCLES: &[MuscleDef] = &[
    // Hip abductors: gluteus medius (Ward: PCSA 33.8, fibre 7.3), three paths.
    MuscleDef { name: "glut_med1", pcsa: 33.8 / 3.0, fibre: 7.3, pennation: 19.0,
        points: &[(Pelvis, [0.03, 0.08, 0.045]), (Femur, GT)] },
    MuscleDef { name: "glut_med2", pcsa: 33.8 / 3.0, fibre: 7.3, pennation: 19.0,
        points: &[(Pelvis, [-0.01, 0.10, 0.045]), (Femur, GT)] },
    MuscleDef { name: "glut_med3", pcsa: 33.8 / 3.0, fibre: 7.3, pennation: 19.0,
        points: &[(Pelvis, [-0.055, 0.075, 0.02]), (Femur, [-0.015, -0.01, 0.055])] },
    // Gluteus minimus (Parvaresh et al. 2019: PCSA 8.29, fibre 10.30).
    MuscleDef { name: "glut_min1", pcsa: 8.29 / 3.0, fibre: 10.3, pennation: 0.0,
        points: &[(Pelvis, [0.03, 0.045, 0.035]), (Femur, [0.005, -0.01, 0.055])] },
    MuscleDef { name: "glut_min2", pcsa: 8.29 / 3.0, fibre: 10.3, pennation: 0.0,
        points: &[(Pelvis, [0.0, 0.055, 0.04]), (Femur, [0.0, -0.01, 0.055])] },
    MuscleDef { name: "glut_min3", pcsa: 8.29 / 3.0, fibre: 10.3, pennation: 0.0,
        points: &[(Pelvis, [-0.03, 0.045, 0.03]), (Femur, [-0.005, -0.01, 0.055])] },
    // Hip extensors: gluteus maximus (Ward: 33.4, fibre 15.7), behind the hip.
    MuscleDef { name: "glut_max1", pcsa: 33.4 / 3.0, fibre: 15.7, pennation: 21.0,
        points: &[(Pelvis, [-0.095, 0.075, -0.01]), (Pelvis, [-0.07, 0.01, 0.045]),
            (Femur, [-0.02, -0.08, 0.045])] },
    MuscleDef { name: "glut_max2", pcsa: 33.4 / 3.0, fibre: 15.7, pennation: 21.0,
        points: &[(Pelvis, [-0.12, 0.03, -0.04]), (Pelvis, [-0.08, -0.03, 0.03]),
            (Femur, [-0.02, -0.09, 0.04])] },
    MuscleDef { name: "glut_max3", pcsa: 33.4 / 3.0, fibre: 15.7, pennation: 21.0,
        points: &[(Pelvis, [-0.12, -0.02, -0.06]), (Pelvis, [-0.075, -0.065, 0.015]),
            (Femur, [-0.015, -0.11, 0.035])] },
    // Hip flexors: iliacus (9.9, 10.7) and psoas (7.7, 11.7) over the pelvic brim and in front
    // of the femoral head to the lesser trochanter.
    MuscleDef { name: "iliacus", pcsa: 9.9, fibre: 10.7, pennation: 14.3,
        points: &[(Pelvis, [-0.005, 0.09, -0.01]), (Pelvis, PELVIC_BRIM),
            (FemurInHipExtension, FEMORAL_HEAD_FRONT), (Femur, LESSER_TROCHANTER)] },
    MuscleDef { name: "psoas", pcsa: 7.7, fibre: 11.7, pennation: 10.7,
        points: &[(Pelvis, [-0.025, 0.14, -0.065]), (Pelvis, PELVIC_BRIM),
            (FemurInHipExtension, FEMORAL_HEAD_FRONT), (Femur, LESSER_TROCHANTER)] },
    // Tensor fasciae latae to Gerdy's tubercle through the iliotibial band. Not in Ward et al.
    // (2009) or Parvaresh et al. (2019): 2.4 cm² is the project's estimate (between pectineus and
    // sartorius, as the muscle's mass suggests), to be replaced by a measured PCSA.
    MuscleDef { name: "tfl", pcsa: 2.4, fibre: 9.5, pennation: 3.0,
        points: &[(Pelvis, [0.04, 0.065, 0.05]), (Femur, [0.015, -0.07, 0.06]),
            (Femur, [0.005, -0.40, 0.04]), (Tibia, [0.02, -0.02, 0.035])] },
    // Sartorius (1.9, 40.3): ASIS, across the front of the thigh, behind the medial condyle.
    MuscleDef { name: "sar", pcsa: 1.9, fibre: 40.3, pennation: 1.3,
        points: &[(Pelvis, [0.045, 0.07, 0.035]), (Femur, [0.02, -0.2, -0.01]),
            (Femur, [-0.015, -0.40, -0.04]), (Tibia, [-0.02, -0.025, -0.035]),
            (Tibia, PES_ANSERINUS)] },
    // Rectus femoris (13.5, 7.6): AIIS over the trochlea to the patella.
    MuscleDef { name: "rect_fem", pcsa: 13.5, fibre: 7.6, pennation: 12.4,
        points: &[(Pelvis, [0.035, 0.035, 0.02]), (Femur, TROCHLEA), (Patella, [0.0; 3]),
            (Tibia, TUBEROSITY)] },
    // Adductors: longus (6.5, 10.8), brevis (5.0, 10.3), magnus (20.5, 14.4) in three paths.
    MuscleDef { name: "add_long", pcsa: 6.5, fibre: 10.8, pennation: 7.1,
        points: &[(Pelvis, [0.035, -0.035, -0.065]), (Femur, [-0.005, -0.21, 0.012])] },
    MuscleDef { name: "add_brev", pcsa: 5.0, fibre: 10.3, pennation: 6.1,
        points: &[(Pelvis, [0.02, -0.05, -0.055]), (Femur, [-0.008, -0.11, 0.02])] },
    MuscleDef { name: "add_mag1", pcsa: 20.5 / 3.0, fibre: 14.4, pennation: 15.5,
        points: &[(Pelvis, [0.0, -0.075, -0.05]), (Femur, [-0.01, -0.12, 0.02])] },
    MuscleDef { name: "add_mag2", pcsa: 20.5 / 3.0, fibre: 14.4, pennation: 15.5,
        points: &[(Pelvis, [-0.03, -0.08, -0.04]), (Femur, [-0.012, -0.23, 0.012])] },
    MuscleDef { name: "add_mag3", pcsa: 20.5 / 3.0, fibre: 14.4, pennation: 15.5,
        points: &[(Pelvis, [-0.055, -0.08, -0.02]), (Femur, [-0.005, -0.40, -0.03])] },
    // Pectineus (Parvaresh et al. 2019: 2.27, 10.38).
    MuscleDef { name: "pect", pcsa: 2.27, fibre: 10.38, pennation: 0.2,
        points: &[(Pelvis, [0.04, -0.01, -0.045]), (Femur, [-0.005, -0.07, 0.015])] },
    // Gracilis (2.2, 22.8): inferior pubic ramus, behind the medial condyle, pes anserinus.
    MuscleDef { name: "grac", pcsa: 2.2, fibre: 22.8, pennation: 8.2,
        points: &[(Pelvis, [0.01, -0.065, -0.075]), (Femur, [-0.015, -0.40, -0.045]),
            (Tibia, [-0.02, -0.03, -0.035]), (Tibia, PES_ANSERINUS)] },
    // Deep external rotators (Parvaresh et al. 2019): piriformis (2.17, 8.37) through the greater
    // sciatic notch; superior and inferior gemelli with obturator internus as one path (0.68 +
    // 1.02 + 3.76 cm², PCSA-weighted fibre 7.7 cm); obturator externus (4.54, 8.04) below the
    // femoral neck to the trochanteric fossa.
    MuscleDef { name: "peri", pcsa: 2.17, fibre: 8.37, pennation: 2.8,
        points: &[(Pelvis, [-0.10, 0.04, -0.065]), (Pelvis, [-0.06, 0.015, 0.0]),
            (Femur, [-0.005, 0.005, 0.055])] },
    MuscleDef { name: "gem", pcsa: 0.68 + 1.02 + 3.76, fibre: 7.7, pennation: 2.0,
        points: &[(Pelvis, [-0.055, -0.02, -0.01]), (Femur, [-0.01, 0.0, 0.05])] },
    MuscleDef { name: "obt_ext", pcsa: 4.54, fibre: 8.04, pennation: 1.7,
        points: &[(Pelvis, [0.01, -0.055, -0.05]), (Femur, [-0.01, -0.03, 0.02]),
            (Femur, [-0.015, 0.0, 0.04])] },
    // Hamstrings from the ischial tuberosity: semimembranosus (18.4, 6.9), semitendinosus
    // (4.9, 19.3) to the pes anserinus, biceps femoris long head (11.3, 9.8) and short head
    // (5.1, 11.0) to the fibular head.
    MuscleDef { name: "semimem", pcsa: 18.4, fibre: 6.9, pennation: 15.1,
        points: &[(Pelvis, ISCHIAL_TUBEROSITY), (Tibia, [-0.025, -0.02, -0.025])] },
    MuscleDef { name: "semiten", pcsa: 4.9, fibre: 19.3, pennation: 12.9,
        points: &[(Pelvis, [-0.055, -0.075, -0.005]), (Tibia, [-0.025, -0.035, -0.03]),
            (Tibia, PES_ANSERINUS)] },
    MuscleDef { name: "bifemlh", pcsa: 11.3, fibre: 9.8, pennation: 11.6,
        points: &[(Pelvis, [-0.055, -0.075, 0.0]), (Tibia, FIBULAR_HEAD)] },
    MuscleDef { name: "bifemsh", pcsa: 5.1, fibre: 11.0, pennation: 12.3,
        points: &[(Femur, [-0.01, -0.22, 0.015]), (Tibia, FIBULAR_HEAD)] },
    // Vasti (medialis 20.6 / 9.7, intermedius 16.7 / 9.9, lateralis 35.1 / 9.9).
    MuscleDef { name: "vas_med", pcsa: 20.6, fibre: 9.7, pennation: 29.6,
        points: &[(Femur, [0.005, -0.20, -0.015]), (Femur, [0.04, -0.40, -0.01]),
            (Femur, TROCHLEA), (Patella, [0.0; 3]), (Tibia, TUBEROSITY)] },
    MuscleDef { name: "vas_int", pcsa: 16.7, fibre: 9.9, pennation: 4.5,
        points: &[(Femur, [0.025, -0.20, 0.015]), (Femur, TROCHLEA), (Patella, [0.0; 3]),
            (Tibia, TUBEROSITY)] },
    MuscleDef { name: "vas_lat", pcsa: 35.1, fibre: 9.9, pennation: 18.4,
        points: &[(Femur, [0.005, -0.18, 0.03]), (Femur, [0.04, -0.40, 0.015]),
            (Femur, TROCHLEA), (Patella, [0.0; 3]), (Tibia, TUBEROSITY)] },
    // Triceps surae: gastrocnemius medial (21.1, 5.1) and lateral (9.7, 5.9) from the femoral
    // condyles behind the tibial condyles; soleus (51.8, 4.4).
    MuscleDef { name: "med_gas", pcsa: 21.1, fibre: 5.1, pennation: 9.9,
        points: &[(Femur, [-0.02, -0.415, -0.025]), (Tibia, [-0.03, -0.02, -0.02]),
            (Foot, CALCANEUS)] },
    MuscleDef { name: "lat_gas", pcsa: 9.7, fibre: 5.9, pennation: 12.0,
        points: &[(Femur, [-0.02, -0.41, 0.025]), (Tibia, [-0.03, -0.02, 0.02]),
            (Foot, CALCANEUS)] },
    MuscleDef { name: "soleus", pcsa: 51.8, fibre: 4.4, pennation: 28.3,
        points: &[(Tibia, [-0.02, -0.12, 0.01]), (Foot, CALCANEUS)] },
    // Deep posterior compartment behind the medial malleolus: tibialis posterior (14.4, 3.8),
    // flexor digitorum longus (4.4, 4.5), flexor hallucis longus (6.9, 5.3).
    MuscleDef { name: "tib_post", pcsa: 14.4, fibre: 3.8, pennation: 13.7,
        points: &[(Tibia, [-0.01, -0.13, 0.0]), (Tibia, [-0.015, -0.40, -0.02]),
            (Foot, [-0.005, -0.04, -0.025]), (Foot, [0.045, -0.04, -0.03])] },
    MuscleDef { name: "flex_dig", pcsa: 4.4, fibre: 4.5, pennation: 13.6,
        points: &[(Tibia, [-0.015, -0.20, -0.005]), (Tibia, [-0.018, -0.405, -0.018]),
            (Foot, [-0.01, -0.05, -0.02]), (Foot, [0.12, -0.065, 0.0]),
            (Toes, [0.19, -0.065, 0.01])] },
    MuscleDef { name: "flex_hal", pcsa: 6.9, fibre: 5.3, pennation: 16.9,
        points: &[(Tibia, [-0.02, -0.26, 0.015]), (Tibia, [-0.022, -0.41, -0.01]),
            (Foot, [-0.015, -0.055, -0.015]), (Foot, [0.12, -0.065, -0.02]),
            (Toes, [0.18, -0.062, -0.025])] },
    // Anterior compartment under the extensor retinaculum: tibialis anterior (10.9, 6.8),
    // extensor digitorum longus (5.6, 6.9; peroneus tertius, a slip of it, is not a path of its
    // own), extensor hallucis longus (2.7, 7.5).
    MuscleDef { name: "tib_ant", pcsa: 10.9, fibre: 6.8, pennation: 9.6,
        points: &[(Tibia, [0.02, -0.15, 0.02]), (Tibia, [0.035, -0.38, -0.005]),
            (Foot, [0.065, -0.045, -0.03])] },
    MuscleDef { name: "ext_dig", pcsa: 5.6, fibre: 6.9, pennation: 10.8,
        points: &[(Tibia, [0.01, -0.09, 0.035]), (Tibia, [0.035, -0.385, 0.01]),
            (Foot, [0.10, -0.025, 0.015]), (Toes, [0.19, -0.045, 0.015])] },
    MuscleDef { name: "ext_hal", pcsa: 2.7, fibre: 7.5, pennation: 9.4,
        points: &[(Tibia, [0.01, -0.22, 0.025]), (Tibia, [0.035, -0.385, -0.005]),
            (Foot, [0.125, -0.035, -0.025]), (Toes, [0.175, -0.045, -0.025])] },
    // Lateral compartment behind the lateral malleolus: peroneus longus (10.4, 5.1) under the
    // cuboid to the first metatarsal, peroneus brevis (4.9, 4.5) to the fifth.
    MuscleDef { name: "per_long", pcsa: 10.4, fibre: 5.1, pennation: 14.1,
        points: &[(Tibia, [-0.005, -0.06, 0.04]), (Tibia, [-0.02, -0.405, 0.03]),
            (Foot, [-0.01, -0.055, 0.04]), (Foot, [0.04, -0.06, 0.03]),
            (Foot, [0.09, -0.06, -0.015])] },
    MuscleDef { name: "per_brev", pcsa: 4.9, fibre: 4.5, pennation: 11.5,
        points: &[(Tibia, [-0.01, -0.26, 0.035]), (Tibia, [-0.02, -0.41, 0.032]),
            (Foot, [0.0, -0.05, 0.04]), (Foot, [0.065, -0.045, 0.045])] },
];

/// Specific tension, N/cm² (Arnold et al. 2010).
pub const SPECIFIC_TENSION: f64 = 61.0;
/// Body mass the PCSA values are taken to describe (Arnold et al. 2010's model), kg.
pub const PCSA_REFERENCE_MASS: f64 = 75.0;
