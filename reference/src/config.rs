//! The discrete (non-numeric) choices of a variant: surfaces, road kind,
//! differentials and layout, maneuver, tire law, vertical model.
//!
//! Each vocabulary is one table (its `ALL`, from the `vocabulary!` macro)
//! from which parsing, listing (`diffsweep presets`) and "did you mean"
//! hints are derived.

/// A vocabulary enum: the names users type, each with its description, from
/// which `ALL` (listing), `name`, `parse` (with "did you mean") and `Display`
/// follow. Exported for the host's vocabularies (e.g. the samplers).
#[macro_export]
macro_rules! vocabulary {
    ($(#[doc = $doc:expr])* $name:ident as $what:literal { $( $(#[doc = $vdoc:expr])* $variant:ident = $text:literal, )* }) => {
        $(#[doc = $doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name { $( $(#[doc = $vdoc])* $variant, )* }
        impl $name {
            /// Every variant with the name users type and its description.
            pub const ALL: &'static [($name, &'static str, &'static str)] = &[ $( ($name::$variant, $text, concat!($($vdoc),*)), )* ];
            /// The name users type.
            pub fn name(self) -> &'static str {
                match self { $( $name::$variant => $text, )* }
            }
            /// Parse a name; the error lists the allowed names and the closest one.
            pub fn parse(s: &str) -> Result<Self, String> {
                for (v, t, _) in Self::ALL {
                    if *t == s { return Ok(*v); }
                }
                let names: Vec<&str> = Self::ALL.iter().map(|x| x.1).collect();
                let hint = $crate::closest(s, names.iter().copied())
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                Err(format!("unknown {} `{}`{}; expected one of: {}", $what, s, hint, names.join(", ")))
            }
        }
        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

vocabulary! {
    /// Road surfaces with the magic-formula coefficients of seed 002, Table 2.
    Surface as "surface" {
        /// Dry tarmac: B 10, C 1.9, D 1.0, E 0.97.
        Dry = "dry",
        /// Wet tarmac: B 12, C 2.3, D 0.82, E 1.0.
        Wet = "wet",
        /// Snow: B 5, C 2.0, D 0.3, E 1.0.
        Snow = "snow",
        /// Ice: B 4, C 2.0, D 0.1, E 1.0.
        Ice = "ice",
    }
}

/// Magic-formula coefficients of one surface (seed 002, Table 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagicFormula {
    /// Stiffness factor B.
    pub b: f64,
    /// Shape factor C.
    pub c: f64,
    /// Peak factor D: the peak friction coefficient μ_p.
    pub d: f64,
    /// Curvature factor E.
    pub e: f64,
}

impl Surface {
    /// The seed 002 Table 2 coefficients.
    pub fn magic_formula(self) -> MagicFormula {
        let (b, c, d, e) = match self {
            Surface::Dry => (10.0, 1.9, 1.0, 0.97),
            Surface::Wet => (12.0, 2.3, 0.82, 1.0),
            Surface::Snow => (5.0, 2.0, 0.3, 1.0),
            Surface::Ice => (4.0, 2.0, 0.1, 1.0),
        };
        MagicFormula { b, c, d, e }
    }
}

/// A rectangle of the ground (global X, Y) with its own surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patch {
    /// X range [x_min, x_max] in metres.
    pub x_m: [f64; 2],
    /// Y range [y_min, y_max] in metres.
    pub y_m: [f64; 2],
    /// Surface inside the rectangle.
    pub surface: Surface,
}

/// At most this many patches per road (a fixed size keeps the GPU struct flat).
pub const MAX_PATCHES: usize = 8;

/// How friction varies over the ground. Numeric details (friction scales per
/// side, split line, transition distance) are parameters in [`crate::Params`].
#[derive(Clone, Debug, PartialEq)]
pub enum RoadSpec {
    /// One surface everywhere.
    Uniform { surface: Surface },
    /// `left` for wheels with global Y above `road.split_y_m`, `right` below.
    Split { left: Surface, right: Surface },
    /// `first` for global X below `road.transition_x_m`, `then` beyond (seed 002 case 1).
    Transition { first: Surface, then: Surface },
    /// `base` everywhere except inside the patches (the first patch that contains a point wins).
    Patches { base: Surface, patches: Vec<Patch> },
}

impl Default for RoadSpec {
    fn default() -> Self {
        RoadSpec::Uniform {
            surface: Surface::Dry,
        }
    }
}

vocabulary! {
    /// Road kinds (the `kind` key of a sweep's `[road]` table).
    RoadKind as "road kind" {
        /// One surface everywhere.
        Uniform = "uniform",
        /// Left and right wheels on different surfaces.
        Split = "split",
        /// One surface, then another beyond a distance.
        Transition = "transition",
        /// A base surface with rectangular patches.
        Patches = "patches",
    }
}

impl RoadSpec {
    /// Which kind of road this is.
    pub fn kind(&self) -> RoadKind {
        match self {
            RoadSpec::Uniform { .. } => RoadKind::Uniform,
            RoadSpec::Split { .. } => RoadKind::Split,
            RoadSpec::Transition { .. } => RoadKind::Transition,
            RoadSpec::Patches { .. } => RoadKind::Patches,
        }
    }
}

vocabulary! {
    /// Differential kinds: an open differential plus the coupling element across
    /// its outputs (docs/model.md §6). Parameters at each place are in `diff.*`.
    DiffKind as "differential" {
        /// Open (bevel or planetary) differential: fixed torque ratio, free speed difference (UAB (25)–(26)).
        Open = "open",
        /// Locked (spool): equal output speeds, any torque split.
        Locked = "locked",
        /// Open differential with a viscous coupling across its outputs, T = C sgn(Δω)|Δω|ⁿ (seed 004 PSS).
        Viscous = "viscous",
        /// Torque-sensing (Torsen, seed 004 TS1–TS3): output torques within the torque bias ratio.
        Torsen = "torsen",
        /// Clutch-pack limited slip: capacity = preload + ramp·|input torque|.
        ClutchLsd = "clutch_lsd",
        /// Active clutch (seed 004 ASS): capacity commanded from |Δω| through a first-order hydraulic lag.
        Active = "active",
    }
}

impl DiffKind {
    /// The parameters a layout may set for this kind: (key in the layout table, parameter field suffix).
    pub fn parameter_keys(self) -> &'static [(&'static str, &'static str)] {
        match self {
            DiffKind::Open | DiffKind::Locked => &[],
            DiffKind::Viscous => &[("c", "viscous_c"), ("n", "viscous_n")],
            DiffKind::Torsen => &[("tbr", "tbr")],
            DiffKind::ClutchLsd => &[("preload_nm", "clutch_preload_nm"), ("ramp", "clutch_ramp")],
            DiffKind::Active => &[
                ("gain_nms", "active_gain_nms"),
                ("lag_s", "active_lag_s"),
                ("max_nm", "active_max_nm"),
            ],
        }
    }
}

vocabulary! {
    /// Which axles are driven.
    Drive as "drive" {
        /// Both axles, through the center differential.
        Awd = "awd",
        /// Front axle only (center differential bypassed).
        Fwd = "fwd",
        /// Rear axle only (center differential bypassed).
        Rwd = "rwd",
        /// Front axle driven; the rear is driven through the center coupling only (on demand; seed 004 PSS/ASS layouts).
        FrontPrimary = "front_primary",
        /// Rear axle driven; the front is driven through the center coupling only (on demand).
        RearPrimary = "rear_primary",
    }
}

/// Differential kinds at the three places, and which axles are driven.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Front axle (inter-wheel) differential.
    pub front: DiffKind,
    /// Center (inter-axle) differential; unused unless `drive` is `awd`.
    pub center: DiffKind,
    /// Rear axle (inter-wheel) differential.
    pub rear: DiffKind,
    /// Driven axles.
    pub drive: Drive,
}

impl Default for Layout {
    fn default() -> Self {
        Layout {
            front: DiffKind::Open,
            center: DiffKind::Open,
            rear: DiffKind::Open,
            drive: Drive::Awd,
        }
    }
}

/// A named layout: the configurations the seeds compare.
#[derive(Clone, Copy, Debug)]
pub struct LayoutPreset {
    pub name: &'static str,
    pub description: &'static str,
    pub layout: Layout,
    /// Parameter values the layout sets (paths in [`crate::PARAMS`]).
    pub sets: &'static [(&'static str, f64)],
}

const fn lay(front: DiffKind, center: DiffKind, rear: DiffKind, drive: Drive) -> Layout {
    Layout {
        front,
        center,
        rear,
        drive,
    }
}

/// Layout presets (usable by name in sweep files).
pub static LAYOUT_PRESETS: &[LayoutPreset] = &[
    LayoutPreset {
        name: "open",
        description: "open differentials at front, center and rear, 4WD",
        layout: lay(DiffKind::Open, DiffKind::Open, DiffKind::Open, Drive::Awd),
        sets: &[],
    },
    LayoutPreset {
        name: "fwd",
        description: "front-wheel drive, open front differential (seed 004 2WD reference)",
        layout: lay(DiffKind::Open, DiffKind::Open, DiffKind::Open, Drive::Fwd),
        sets: &[],
    },
    LayoutPreset {
        name: "rwd",
        description: "rear-wheel drive, open rear differential (seed 004 2WD reference)",
        layout: lay(DiffKind::Open, DiffKind::Open, DiffKind::Open, Drive::Rwd),
        sets: &[],
    },
    LayoutPreset {
        name: "fwd_ts_front",
        description:
            "FWD with a torque-sensing front differential, TBR 2.07 (seed 004, 2WD split-μ test)",
        layout: lay(DiffKind::Torsen, DiffKind::Open, DiffKind::Open, Drive::Fwd),
        sets: &[("diff.front_tbr", 2.07)],
    },
    LayoutPreset {
        name: "rwd_ts_rear",
        description:
            "RWD with a torque-sensing rear differential, TBR 2.07 (seed 004, 2WD split-μ test)",
        layout: lay(DiffKind::Open, DiffKind::Open, DiffKind::Torsen, Drive::Rwd),
        sets: &[("diff.rear_tbr", 2.07)],
    },
    LayoutPreset {
        name: "s004_ass_center",
        description: "seed 004 Fig. 17(a): front-primary, active clutch (ASS) to the rear",
        layout: lay(
            DiffKind::Open,
            DiffKind::Active,
            DiffKind::Open,
            Drive::FrontPrimary,
        ),
        sets: &[],
    },
    LayoutPreset {
        name: "s004_pss_center",
        description: "seed 004 Fig. 17(b): front-primary, viscous coupling (PSS) to the rear",
        layout: lay(
            DiffKind::Open,
            DiffKind::Viscous,
            DiffKind::Open,
            Drive::FrontPrimary,
        ),
        sets: &[],
    },
    LayoutPreset {
        name: "s004_open_center",
        description: "seed 004 Fig. 17(c): open center differential",
        layout: lay(DiffKind::Open, DiffKind::Open, DiffKind::Open, Drive::Awd),
        sets: &[],
    },
    LayoutPreset {
        name: "s004_ts_center",
        description: "seed 004 Fig. 17(c): torque-sensing center differential, TBR 3",
        layout: lay(DiffKind::Open, DiffKind::Torsen, DiffKind::Open, Drive::Awd),
        sets: &[("diff.center_tbr", 3.0)],
    },
    LayoutPreset {
        name: "s004_open_pss_center",
        description: "seed 004 Fig. 17(d): open center differential with a viscous coupling (PSS)",
        layout: lay(
            DiffKind::Open,
            DiffKind::Viscous,
            DiffKind::Open,
            Drive::Awd,
        ),
        sets: &[],
    },
    LayoutPreset {
        name: "s002_open_open",
        description: "seed 002: open front and rear axle differentials (open transfer box)",
        layout: lay(DiffKind::Open, DiffKind::Open, DiffKind::Open, Drive::Awd),
        sets: &[],
    },
    LayoutPreset {
        name: "s002_open_torsen",
        description: "seed 002: open front, Torsen rear axle differential",
        layout: lay(DiffKind::Open, DiffKind::Open, DiffKind::Torsen, Drive::Awd),
        sets: &[("diff.rear_tbr", 3.0)],
    },
    LayoutPreset {
        name: "s002_torsen_open",
        description: "seed 002: Torsen front, open rear axle differential",
        layout: lay(DiffKind::Torsen, DiffKind::Open, DiffKind::Open, Drive::Awd),
        sets: &[("diff.front_tbr", 3.0)],
    },
    LayoutPreset {
        name: "s002_torsen_torsen",
        description: "seed 002: Torsen front and rear axle differentials",
        layout: lay(
            DiffKind::Torsen,
            DiffKind::Open,
            DiffKind::Torsen,
            Drive::Awd,
        ),
        sets: &[("diff.front_tbr", 3.0), ("diff.rear_tbr", 3.0)],
    },
    LayoutPreset {
        name: "locked",
        description: "locked center and rear, open front (the issue's sweep example)",
        layout: lay(
            DiffKind::Open,
            DiffKind::Locked,
            DiffKind::Locked,
            Drive::Awd,
        ),
        sets: &[],
    },
];

/// Look a layout preset up by name.
pub fn layout_preset(name: &str) -> Result<&'static LayoutPreset, String> {
    LAYOUT_PRESETS
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| {
            let hint = crate::util::closest(name, LAYOUT_PRESETS.iter().map(|l| l.name))
                .map(|c| format!(" (did you mean `{c}`?)"))
                .unwrap_or_default();
            let names: Vec<&str> = LAYOUT_PRESETS.iter().map(|l| l.name).collect();
            format!(
                "unknown layout preset `{name}`{hint}; expected one of: {}",
                names.join(", ")
            )
        })
}

vocabulary! {
    /// Maneuvers.
    ManeuverKind as "maneuver" {
        /// Straight launch from `maneuver.initial_speed_mps` with constant throttle.
        Launch = "launch",
        /// Straight coast with zero motor torque from `maneuver.initial_speed_mps`.
        CoastDown = "coast_down",
        /// Constant speed, steer closed-loop to a turn of `maneuver.radius_m`.
        SteadyTurn = "steady_turn",
        /// Ramp to +A, dwell, ramp to −A and hold (UAB fishhook), speed held.
        Fishhook = "fishhook",
        /// Fast ramp to A and hold (seed 004 step steer).
        StepSteer = "step_steer",
        /// +A for a dwell, then −A for a dwell, then straight (seed 004 double step steer).
        DoubleStepSteer = "double_step_steer",
        /// Steer rising at a constant rate up to A (seed 004 ramp steer).
        RampSteer = "ramp_steer",
        /// Sine with dwell (FMVSS 126 shape): 3/4 of a sine, dwell at the second peak, last quarter.
        SineDwell = "sine_dwell",
        /// Follow a drive-cycle speed schedule (UDDS, HWFET, US06 or a CSV) with a PI(D) driver
        /// (seed 003), straight ahead; accelerator and blended brakes.
        DriveCycle = "drive_cycle",
    }
}

vocabulary! {
    /// Where the traction energy comes from.
    Powertrain as "powertrain" {
        /// Traction motor fed by an ideal source: no battery, no pack mass, no energy metrics.
        Ideal = "ideal",
        /// Battery-electric: motor with its efficiency map and the battery (pack mass added).
        Electric = "electric",
        /// UAB series hybrid: battery-electric plus an engine-generator set under thermostat SOC control.
        SeriesHybrid = "series_hybrid",
        /// Seed 002: generic combustion engine, launch clutch and a gearbox with a shift schedule (no motor).
        Combustion = "combustion",
    }
}

impl Powertrain {
    /// Whether the powertrain has a traction battery.
    pub fn has_battery(self) -> bool {
        matches!(self, Powertrain::Electric | Powertrain::SeriesHybrid)
    }
}

vocabulary! {
    /// What the driver does with the accelerator during a steer maneuver.
    SpeedControl as "speed control" {
        /// PI controller holds `maneuver.initial_speed_mps` (UAB holds speed constant).
        Hold = "hold",
        /// Constant `maneuver.throttle` (1 = wide open throttle).
        Throttle = "throttle",
        /// Throttle released: zero motor torque.
        Release = "release",
    }
}

impl ManeuverKind {
    /// The speed control a maneuver uses unless the sweep says otherwise.
    pub fn default_speed_control(self) -> SpeedControl {
        match self {
            ManeuverKind::Launch => SpeedControl::Throttle,
            ManeuverKind::CoastDown => SpeedControl::Release,
            _ => SpeedControl::Hold,
        }
    }
}

vocabulary! {
    /// Longitudinal/lateral tire law.
    TireModel as "tire model" {
        /// Simplified magic formula of seed 002 eq. (11) with the surface's B, C, D, E.
        MagicFormula = "magic_formula",
        /// UAB exponential slip law (30) longitudinally, linear cornering with saturation laterally.
        Exponential = "exponential",
    }
}

vocabulary! {
    /// Normal-load model.
    Vertical as "vertical model" {
        /// Quasi-static load transfer only (UAB (3)–(8)).
        Static = "static",
        /// Plus a quarter car per corner (UAB (9)–(11)) under the body's heave, roll and pitch, over each side's
        /// road-height profile.
        QuarterCar = "quarter_car",
    }
}

/// Everything discrete about one variant.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    pub layout: Layout,
    pub maneuver: ManeuverKind,
    pub speed_control: SpeedControl,
    pub road: RoadSpec,
    pub tire_model: TireModel,
    pub vertical: Vertical,
    pub powertrain: Powertrain,
    /// The speed schedule of the `drive_cycle` maneuver (None for the others).
    pub cycle: Option<&'static crate::cycle::DriveCycle>,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            layout: Layout::default(),
            maneuver: ManeuverKind::Launch,
            speed_control: SpeedControl::Throttle,
            road: RoadSpec::default(),
            tire_model: TireModel::MagicFormula,
            vertical: Vertical::Static,
            powertrain: Powertrain::Ideal,
            cycle: None,
        }
    }
}

impl Config {
    /// A config for a maneuver with its default speed control.
    pub fn for_maneuver(maneuver: ManeuverKind) -> Self {
        Config {
            maneuver,
            speed_control: maneuver.default_speed_control(),
            cycle: if maneuver == ManeuverKind::DriveCycle {
                crate::cycle::builtin_cycle("udds")
            } else {
                None
            },
            ..Config::default()
        }
    }
}
