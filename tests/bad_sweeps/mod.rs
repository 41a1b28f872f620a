//! The bad sweep files of the CLI tests, in one place: tests/cli_errors.rs
//! checks the reader's error for each, tests/fuzz_parsers.rs keeps its
//! regressions here, and tests/schema_files.rs checks that the JSON Schema
//! (`diffsweep schema`) rejects those a schema can catch.
#![allow(dead_code)]

/// A sweep the reader accepts; the cases below are edits of it.
pub const GOOD: &str = r#"name = "errors"
seed = 1
samples = 4
sampler = "random"
vehicle = "suv"

[maneuver]
kind = "launch"
duration_s = 0.05

[road]
kind = "split"
left = "ice"
right = "dry"

[layouts]
open = { front = "open", center = "open", rear = "open" }

[vary]
"vehicle.mass_kg" = { uniform = [1900.0, 2100.0] }
"#;

/// One bad sweep: `GOOD` with each `(from, to)` of `edits` replaced in turn
/// (every occurrence), the text the error must point at, and what it says.
pub struct Bad {
    pub tag: &'static str,
    pub edits: &'static [(&'static str, &'static str)],
    pub at: &'static str,
    pub says: &'static [&'static str],
}

impl Bad {
    /// `GOOD` with the edits applied.
    pub fn text(&self) -> String {
        self.edits
            .iter()
            .fold(GOOD.to_string(), |t, (from, to)| t.replace(from, to))
    }
}

/// The edit of `GOOD` into a drive cycle (UDDS) sweep.
pub const TO_CYCLE: (&str, &str) = (
    "kind = \"launch\"\nduration_s = 0.05",
    "kind = \"drive_cycle\"\ncycle = \"udds\"",
);

/// An unknown top-level key.
pub const TOP_KEY: &[Bad] = &[Bad {
    tag: "topkey",
    edits: &[("sampler = ", "samplr = ")],
    at: "samplr",
    says: &[
        "unknown key `samplr`",
        "did you mean `sampler`",
        "expected one of",
    ],
}];

/// An unknown parameter path in [vary].
pub const VARY_PARAM: &[Bad] = &[Bad {
    tag: "param",
    edits: &[("vehicle.mass_kg", "vehicle.mas_kg")],
    at: "\"vehicle.mas_kg\"",
    says: &[
        "unknown parameter `vehicle.mas_kg`",
        "did you mean `vehicle.mass_kg`",
    ],
}];

/// An unknown key in [maneuver].
pub const MANEUVER_KEY: &[Bad] = &[Bad {
    tag: "mkey",
    edits: &[("duration_s = 0.05", "duraton_s = 0.05")],
    at: "duraton_s",
    says: &[
        "unknown key `duraton_s` in [maneuver]",
        "did you mean `duration_s`",
    ],
}];

/// An unknown distribution.
pub const DISTRIBUTION: &[Bad] = &[Bad {
    tag: "dist",
    edits: &[(
        "{ uniform = [1900.0, 2100.0] }",
        "{ unifrom = [1900.0, 2100.0] }",
    )],
    at: "unifrom",
    says: &["unknown distribution `unifrom`", "did you mean `uniform`"],
}];

/// Values of the wrong type.
pub const WRONG_TYPES: &[Bad] = &[
    Bad {
        tag: "type-samples",
        edits: &[("samples = 4", "samples = \"four\"")],
        at: "\"four\"",
        says: &["`samples` must be a non-negative integer, found string"],
    },
    Bad {
        tag: "type-duration",
        edits: &[("duration_s = 0.05", "duration_s = \"long\"")],
        at: "\"long\"",
        says: &["must be a number, found string"],
    },
    Bad {
        tag: "type-vary",
        edits: &[("{ uniform = [1900.0, 2100.0] }", "true")],
        at: "true",
        says: &[
            "`vehicle.mass_kg` is a boolean",
            "expected a number (a fixed value) or a table",
        ],
    },
    Bad {
        tag: "type-seed",
        edits: &[("seed = 1", "seed = 1.5")],
        at: "1.5",
        says: &["`seed` must be a non-negative integer, found the float 1.5"],
    },
];

/// Values outside their allowed range.
pub const OUT_OF_RANGE: &[Bad] = &[
    Bad {
        tag: "range-uniform",
        edits: &[("[1900.0, 2100.0]", "[10.0, 2100.0]")],
        at: "{ uniform",
        says: &["leaves the allowed range", "[50, 100000] kg"],
    },
    // An untruncated normal reaches about ±8.1 sd at the extreme draws.
    Bad {
        tag: "range-normal",
        edits: &[(
            "{ uniform = [1900.0, 2100.0] }",
            "{ normal = { mean = 100.0, sd = 10.0 } }",
        )],
        at: "{ normal",
        says: &["leaves the allowed range", "truncate it with `min`/`max`"],
    },
    Bad {
        tag: "range-fixed",
        edits: &[("duration_s = 0.05", "duration_s = -1.0")],
        at: "-1.0",
        says: &[
            "maneuver.duration_s",
            "expected a finite value in [0.001, 20000] s",
        ],
    },
    Bad {
        tag: "range-samples",
        edits: &[("samples = 4", "samples = 0")],
        at: "0\nsampler",
        says: &["at least 1"],
    },
];

/// Unknown presets and vocabulary names.
pub const UNKNOWN_NAMES: &[Bad] = &[
    Bad {
        tag: "preset",
        edits: &[("vehicle = \"suv\"", "vehicle = \"suvv\"")],
        at: "\"suvv\"",
        says: &[
            "unknown vehicle preset `suvv`",
            "did you mean `suv`",
            "seed002",
        ],
    },
    Bad {
        tag: "surface",
        edits: &[("left = \"ice\"", "left = \"icy\"")],
        at: "\"icy\"",
        says: &["unknown surface `icy`", "did you mean `ice`"],
    },
    Bad {
        tag: "maneuver",
        edits: &[("kind = \"launch\"", "kind = \"lanch\"")],
        at: "\"lanch\"",
        says: &["did you mean `launch`"],
    },
    Bad {
        tag: "sampler",
        edits: &[("sampler = \"random\"", "sampler = \"sobl\"")],
        at: "\"sobl\"",
        says: &["did you mean `sobol`"],
    },
];

/// A vehicle file that does not exist.
pub const MISSING_VEHICLE: &[Bad] = &[Bad {
    tag: "novehicle",
    edits: &[("vehicle = \"suv\"", "vehicle = \"vehicles/nowhere.toml\"")],
    at: "\"vehicles/nowhere.toml\"",
    says: &["cannot read vehicle file", "nowhere.toml"],
}];

/// Unknown differentials and layout keys.
pub const UNKNOWN_DIFFERENTIALS: &[Bad] = &[
    Bad {
        tag: "diff",
        edits: &[("front = \"open\"", "front = \"opn\"")],
        at: "\"opn\"",
        says: &["layout `open`, `front`", "did you mean `open`"],
    },
    Bad {
        tag: "diff-key",
        edits: &[("center = \"open\"", "centre = \"open\"")],
        at: "centre",
        says: &[
            "unknown key `centre` in layout `open`",
            "did you mean `center`",
        ],
    },
];

/// Differential parameters of another kind or out of range; an unknown layout preset.
pub const DIFFERENTIAL_PARAMETERS: &[Bad] = &[
    Bad {
        tag: "diff-param",
        edits: &[(
            "front = \"open\"",
            "front = { torsen = { tbr = 3.0, preload_nm = 10.0 } }",
        )],
        at: "preload_nm",
        says: &[
            "unknown parameter `preload_nm` of `torsen`",
            "expected one of: tbr",
        ],
    },
    Bad {
        tag: "diff-range",
        edits: &[("rear = \"open\"", "rear = { torsen = { tbr = 0.5 } }")],
        at: "0.5",
        says: &["layout `open`"],
    },
    Bad {
        tag: "diff-preset",
        edits: &[(
            "open = { front = \"open\", center = \"open\", rear = \"open\" }",
            "ts = \"s004_ts_centre\"",
        )],
        at: "\"s004_ts_centre\"",
        says: &[
            "unknown layout preset `s004_ts_centre`",
            "did you mean `s004_ts_center`",
        ],
    },
];

/// Settings that contradict each other.
pub const INCONSISTENT: &[Bad] = &[
    // A [sensitivity] table with a sampler other than saltelli.
    Bad {
        tag: "sensitivity-sampler",
        edits: &[("[vary]\n", "[sensitivity]\nsecond_order = true\n\n[vary]\n")],
        at: "sensitivity]\n",
        says: &["[sensitivity] needs sampler = \"saltelli\""],
    },
    // The same parameter set in [maneuver] and [vary].
    Bad {
        tag: "twice",
        edits: &[("[vary]\n", "[vary]\n\"maneuver.duration_s\" = 1.0\n")],
        at: "\"maneuver.duration_s\"",
        says: &["already set on line 9"],
    },
    // A grid needs discrete levels.
    Bad {
        tag: "grid",
        edits: &[
            ("sampler = \"random\"", "sampler = \"grid\""),
            ("samples = 4\n", ""),
        ],
        at: "\"vehicle.mass_kg\"",
        says: &["needs discrete levels", "linspace"],
    },
    // A road key that belongs to another road kind.
    Bad {
        tag: "roadkey",
        edits: &[("right = \"dry\"", "right = \"dry\"\nsurface = \"wet\"")],
        at: "surface = \"wet\"",
        says: &["does not apply to a road of kind \"split\""],
    },
    // The median variant fails the model's validation (step longer than the run).
    Bad {
        tag: "nominal",
        edits: &[
            ("[road]", "[sim]\ndt_s = 0.01\n\n[road]"),
            ("duration_s = 0.05", "duration_s = 0.005"),
        ],
        at: "0.01\n",
        says: &["invalid", "sim.dt_s"],
    },
];

/// Drive-cycle mistakes: a missing or unknown cycle, a cycle on another maneuver, a speed control on a drive cycle, an unknown powertrain.
pub const DRIVE_CYCLE: &[Bad] = &[
    Bad {
        tag: "cyc-missing",
        edits: &[TO_CYCLE, ("cycle = \"udds\"", "")],
        at: "\"drive_cycle\"",
        says: &["needs `cycle`", "udds, hwfet, us06"],
    },
    Bad {
        tag: "cyc-unknown",
        edits: &[TO_CYCLE, ("cycle = \"udds\"", "cycle = \"uds\"")],
        at: "\"uds\"",
        says: &["unknown drive cycle `uds`", "did you mean `udds`"],
    },
    Bad {
        tag: "cyc-wrong-maneuver",
        edits: &[("duration_s = 0.05", "duration_s = 0.05\ncycle = \"udds\"")],
        at: "cycle =",
        says: &["applies only to maneuver `drive_cycle`"],
    },
    Bad {
        tag: "cyc-speed-control",
        edits: &[
            TO_CYCLE,
            (
                "cycle = \"udds\"",
                "cycle = \"udds\"\nspeed_control = \"hold\"",
            ),
        ],
        at: "speed_control",
        says: &["does not apply to maneuver `drive_cycle`"],
    },
    Bad {
        tag: "cyc-powertrain",
        edits: &[
            TO_CYCLE,
            (
                "vehicle = \"suv\"",
                "vehicle = \"suv\"\npowertrain = \"hybrid\"",
            ),
        ],
        at: "\"hybrid\"",
        says: &["unknown powertrain `hybrid`", "series_hybrid"],
    },
];

/// Misspelt vocabulary names: (text of `GOOD`, replacement for its first
/// occurrence, what the error says).
pub const VOCABULARY: &[(&str, &str, &str)] = &[
    (
        "kind = \"launch\"",
        "kind = \"lanch\"",
        "unknown maneuver `lanch` (did you mean `launch`?)",
    ),
    (
        "kind = \"split\"",
        "kind = \"splt\"",
        "unknown road kind `splt`",
    ),
    ("left = \"ice\"", "left = \"icy\"", "unknown surface `icy`"),
    (
        "sampler = \"random\"",
        "sampler = \"rand\"",
        "unknown sampler `rand`",
    ),
    (
        "front = \"open\"",
        "front = \"opne\"",
        "unknown differential `opne`",
    ),
    (
        "vehicle = \"suv\"",
        "vehicle = \"suv\"\ntire_model = \"magic\"",
        "unknown tire model `magic`",
    ),
    (
        "vehicle = \"suv\"",
        "vehicle = \"suv\"\nvertical = \"quarter\"",
        "unknown vertical model `quarter`",
    ),
    (
        "duration_s = 0.05",
        "duration_s = 0.05\nspeed_control = \"holdd\"",
        "unknown speed control `holdd`",
    ),
    (
        "rear = \"open\" }",
        "rear = \"open\", drive = \"4wd\" }",
        "unknown drive `4wd`",
    ),
];

/// Every list of [`Bad`] cases above.
pub const ALL: &[&[Bad]] = &[
    TOP_KEY,
    VARY_PARAM,
    MANEUVER_KEY,
    DISTRIBUTION,
    WRONG_TYPES,
    OUT_OF_RANGE,
    UNKNOWN_NAMES,
    MISSING_VEHICLE,
    UNKNOWN_DIFFERENTIALS,
    DIFFERENTIAL_PARAMETERS,
    INCONSISTENT,
    DRIVE_CYCLE,
];

/// The fuzzing regressions of tests/fuzz_parsers.rs whose input is one sweep
/// text: two layouts × 2^63 samples (wrapped to zero variants).
pub const TWO_LAYOUTS_2_POW_63_SAMPLES: &str =
    "samples = 9223372036854775808\n[maneuver]\nkind = \"launch\"\n[layouts]\na = \"open\"\nb = \"open\"\n";
/// A grid linspace of 10^12 levels (exhausted memory).
pub const GRID_OF_A_TRILLION_LEVELS: &str = "sampler = \"grid\"\n[maneuver]\nkind = \"launch\"\n[vary]\n\"vehicle.mass_kg\" = { linspace = [1900, 2100, 1000000000000] }\n";
/// Choice weights whose sum overflows (always drew the last value).
pub const WEIGHTS_WITH_AN_INFINITE_SUM: &str = "samples = 8\n[maneuver]\nkind = \"launch\"\n[vary]\n\"vehicle.mass_kg\" = { choice = [1900, 2000], weights = [1e308, 1e308] }\n";
/// The most negative 64-bit integer as a mass (was "not a number").
pub const THE_MOST_NEGATIVE_INTEGER: &str = "samples = 2\n[maneuver]\nkind = \"launch\"\n[vary]\n\"vehicle.mass_kg\" = -9223372036854775808\n";

/// Those regressions by name.
pub const REGRESSIONS: &[(&str, &str)] = &[
    ("reg-2-pow-63-samples", TWO_LAYOUTS_2_POW_63_SAMPLES),
    ("reg-trillion-levels", GRID_OF_A_TRILLION_LEVELS),
    ("reg-infinite-weights", WEIGHTS_WITH_AN_INFINITE_SUM),
    ("reg-most-negative", THE_MOST_NEGATIVE_INTEGER),
];

/// A vehicle file with a misspelt parameter (tests/cli_errors.rs).
pub const MISSPELT_VEHICLE: &str = "base = \"suv\"\n[vehicle]\nmass_kgg = 1500\n";

/// A bad user table of a vehicle file (tests/component_maps.rs): the vehicle
/// file `car.toml`'s text, the table file `table.csv` it may name, where the
/// error points (`file:line:column`) and what it says.
pub struct BadTable {
    pub tag: &'static str,
    pub vehicle: &'static str,
    pub csv: &'static str,
    pub at: &'static str,
    pub says: &'static [&'static str],
}

/// A vehicle file naming `table.csv` as its motor map.
pub const MOTOR_CSV_VEHICLE: &str = "base = \"suv\"\n[motor]\nefficiency_map = \"table.csv\"\n";

/// Bad user tables, each with file:line:column.
pub const BAD_TABLES: &[BadTable] = &[
    BadTable {
        tag: "map-nonmonotone",
        vehicle: MOTOR_CSV_VEHICLE,
        csv: "efficiency @ torque_nm x speed_rpm,0,3000,2000\n0,0.5,0.6,0.7\n300,0.8,0.9,0.9\n",
        at: "table.csv:1:43:",
        says: &["`motor.efficiency_map`", "must increase strictly: 2000 after 3000"],
    },
    BadTable {
        tag: "map-nan",
        vehicle: MOTOR_CSV_VEHICLE,
        csv: "# a comment\nefficiency @ torque_nm x speed_rpm,0,1000,2000\n0,0.5,0.6,0.7\n300,0.8,NaN,0.9\n",
        at: "table.csv:4:9:",
        says: &["value NaN must be finite and in (0, 1]"],
    },
    BadTable {
        tag: "map-unit",
        vehicle: MOTOR_CSV_VEHICLE,
        csv: "efficiency @ torque_lbft x speed_rpm,0,1000\n0,0.5,0.6\n300,0.8,0.9\n",
        at: "table.csv:1:1:",
        says: &["unknown torque axis `torque_lbft`", "torque_nm, torque_fraction"],
    },
    BadTable {
        tag: "map-header",
        vehicle: MOTOR_CSV_VEHICLE,
        csv: "torque,1000,2000\n0,0.5,0.6\n",
        at: "table.csv:1:1:",
        says: &["header cell `torque`", "VALUE @ TORQUE_AXIS x SPEED_AXIS"],
    },
    BadTable {
        tag: "map-missing",
        vehicle: "base = \"suv\"\n[motor]\nefficiency_map = \"nothere.csv\"\n",
        csv: "",
        at: "car.toml:3:18:",
        says: &["`motor.efficiency_map`", "cannot read the table file", "nothere.csv"],
    },
    BadTable {
        tag: "map-ragged",
        vehicle: MOTOR_CSV_VEHICLE,
        csv: "efficiency @ torque_nm x speed_rpm,0,1000,2000\n0,0.5,0.6,0.7\n300,0.8,0.9\n",
        at: "table.csv:3:1:",
        says: &["this row has 2 values; the speed axis has 3 points"],
    },
    BadTable {
        tag: "map-efficiency-above-1",
        vehicle: MOTOR_CSV_VEHICLE,
        csv: "efficiency @ torque_nm x speed_rpm,0,1000\n0,0.5,0.6\n300,0.8,1.2\n",
        at: "table.csv:3:9:",
        says: &["value 1.2 must be finite and in (0, 1]"],
    },
    BadTable {
        tag: "map-inline-nonmonotone",
        vehicle: "base = \"suv\"\n[motor.efficiency_map]\ntorque_nm = [0, 300, 200]\nspeed_rpm = [0, 1000]\nefficiency = [[0.5, 0.6], [0.8, 0.9], [0.8, 0.9]]\n",
        csv: "",
        at: "car.toml:3:22:",
        says: &["`motor.efficiency_map`", "torque axis must increase strictly: 200 after 300"],
    },
    BadTable {
        tag: "fuel-unit",
        vehicle: "base = \"suv\"\n[engine]\nfuel_map = \"table.csv\"\n",
        csv: "efficiency @ torque_nm x speed_rpm,1000,2000\n0,0.5,0.6\n300,0.8,0.9\n",
        at: "table.csv:1:1:",
        says: &["`engine.fuel_map`", "unknown value `efficiency`", "bsfc_gpkwh, bsfc_relative, fuel_gps"],
    },
    BadTable {
        tag: "soc-range",
        vehicle: "base = \"suv\"\n[battery]\nsoc_table = \"table.csv\"\n",
        csv: "soc,ocv_v\n0,300\n0.5,360\n1.2,400\n",
        at: "table.csv:4:1:",
        says: &["`battery.soc_table`", "SOC axis value 1.2 is outside [0, 1]"],
    },
    BadTable {
        tag: "soc-ragged",
        vehicle: "base = \"suv\"\n[battery]\nsoc_table = \"table.csv\"\n",
        csv: "soc,ocv_v,resistance_ohm\n0,300,0.1\n0.5,360\n1,400,0.1\n",
        at: "table.csv:3:1:",
        says: &["this row has 2 values; the header has 3 columns"],
    },
];
