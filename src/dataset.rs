//! Recorded demonstrations: one row a step, with the sensors the teacher
//! saw, the behaviour input, the teacher's turn and where the robot was.
//!
//! CSV columns: `step,behavior,d0..d16,c0..c16,turn,x,y,heading,captured,collided`
//! where `turn` and `heading` are degrees, `x, y` the pose at which the sensors
//! were read, and `captured, collided` (0/1) what executing `turn` did.

use crate::robot::N_SENSORS;
use crate::Fnv1a;
use std::fmt::Write as _;
use std::path::Path;

/// One recorded step.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The step's index in the recording (stage 2 continues stage 1's count).
    pub step: u64,
    /// The behaviour's index ([`crate::controller::Behavior::index`]): 0
    /// (EE), 1 (TS) or 2 (a taught behaviour).
    pub behavior: u8,
    /// The 17 distance readings in [0, 1] (with sensor noise), sensor 0 the
    /// rightmost.
    pub distance: [f64; N_SENSORS],
    /// The 17 colour codes (what each ray hit; `robot::Hit::code`).
    pub colour: [f64; N_SENSORS],
    /// The teacher's turn, degrees, left positive, clamped to ±15°.
    pub turn_deg: f64,
    /// Where the robot was when the sensors were read, d.u.
    pub x: f64,
    /// Where the robot was when the sensors were read, d.u.
    pub y: f64,
    /// The robot's heading then, degrees.
    pub heading_deg: f64,
    /// Executing `turn_deg` captured a target.
    pub captured: bool,
    /// Executing `turn_deg` began a new contact with an obstacle.
    pub collided: bool,
}

/// A recorded dataset.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dataset {
    /// The rows, in recorded order.
    pub samples: Vec<Sample>,
}

/// What is wrong with a dataset file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
#[allow(missing_docs)] // fields: `file` the data file, `line` 1-based, the rest as the message says
pub enum DatasetError {
    /// The file could not be read (missing, unreadable, over the size limit).
    #[error("{file}: cannot read data file: {err}")]
    Io { file: String, err: std::io::Error },
    /// The first line is not the expected CSV header.
    #[error("{file}: the header does not match: expected `{expected}`")]
    Header { file: String, expected: String },
    /// A row has the wrong number of comma-separated fields.
    #[error("{file}:{line}: expected {expected} fields, found {found}")]
    FieldCount { file: String, line: usize, expected: usize, found: usize },
    /// A field does not parse or is out of range.
    #[error("{file}:{line}: field `{field}`: {why}")]
    Field { file: String, line: usize, field: String, why: String },
    /// The file has a header and no rows.
    #[error("{file}: no samples")]
    Empty { file: String },
}

/// The CSV header: the sensor columns are named as the reservoir's inputs.
pub fn header() -> String {
    let names = crate::inputs::input_names();
    format!("step,behavior,{},turn,x,y,heading,captured,collided", names[..2 * N_SENSORS].join(","))
}

const N_COLUMNS: usize = 2 + 2 * N_SENSORS + 6;

fn column_name(k: usize) -> String {
    match k {
        0 => "step".into(),
        1 => "behavior".into(),
        k if k < 2 + N_SENSORS => format!("d{}", k - 2),
        k if k < 2 + 2 * N_SENSORS => format!("c{}", k - 2 - N_SENSORS),
        k => ["turn", "x", "y", "heading", "captured", "collided"][k - 2 - 2 * N_SENSORS].into(),
    }
}

#[cfg(test)]
impl Sample {
    /// A sample of readings, behaviour and turn only, at the origin (for
    /// tests of fits).
    pub(crate) fn bare(
        step: u64,
        behavior: u8,
        distance: [f64; N_SENSORS],
        colour: [f64; N_SENSORS],
        turn_deg: f64,
    ) -> Sample {
        Sample {
            step,
            behavior,
            distance,
            colour,
            turn_deg,
            x: 0.0,
            y: 0.0,
            heading_deg: 0.0,
            captured: false,
            collided: false,
        }
    }
}

impl Dataset {
    /// The CSV text (6 decimals for readings, enough for noise of std 0.1).
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.samples.len() * 300);
        out.push_str(&header());
        out.push('\n');
        for s in &self.samples {
            let _ = write!(out, "{},{}", s.step, s.behavior);
            for d in &s.distance {
                let _ = write!(out, ",{d:.6}");
            }
            for c in &s.colour {
                let _ = write!(out, ",{c}");
            }
            let _ = writeln!(
                out,
                ",{:.6},{:.6},{:.6},{:.6},{},{}",
                s.turn_deg,
                s.x,
                s.y,
                s.heading_deg,
                u8::from(s.captured),
                u8::from(s.collided)
            );
        }
        out
    }

    /// Reads a dataset written by [`Dataset::to_csv`], of at most
    /// [`crate::io::DATA_LIMIT_BYTES`].
    pub fn load(path: &Path) -> Result<Dataset, DatasetError> {
        let file = path.display().to_string();
        let text = crate::io::read_text_capped(path, crate::io::DATA_LIMIT_BYTES)
            .map_err(|err| DatasetError::Io { file: file.clone(), err })?;
        Dataset::from_csv(&text, &file)
    }

    /// Parses CSV text; `file` names it in errors.
    pub fn from_csv(text: &str, file: &str) -> Result<Dataset, DatasetError> {
        let mut lines = text.lines();
        let expected = header();
        if lines.next().map(str::trim) != Some(expected.as_str()) {
            return Err(DatasetError::Header { file: file.into(), expected });
        }
        let mut samples = Vec::new();
        for (n, line) in lines.enumerate() {
            let line_no = n + 2;
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != N_COLUMNS {
                return Err(DatasetError::FieldCount {
                    file: file.into(),
                    line: line_no,
                    expected: N_COLUMNS,
                    found: fields.len(),
                });
            }
            let bad = |k: usize, why: String| DatasetError::Field {
                file: file.into(),
                line: line_no,
                field: column_name(k),
                why,
            };
            let num = |k: usize| -> Result<f64, DatasetError> {
                let v: f64 = fields[k].trim().parse().map_err(|e| bad(k, format!("`{}`: {e}", fields[k])))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad(k, format!("`{}` is not finite", fields[k])))
                }
            };
            let flag = |k: usize| -> Result<bool, DatasetError> {
                match fields[k].trim() {
                    "0" => Ok(false),
                    "1" => Ok(true),
                    other => Err(bad(k, format!("`{other}` is not 0 or 1"))),
                }
            };
            let step = fields[0].trim().parse::<u64>().map_err(|e| bad(0, format!("`{}`: {e}", fields[0])))?;
            let behavior = match fields[1].trim() {
                "0" => 0,
                "1" => 1,
                "2" => 2,
                other => return Err(bad(1, format!("`{other}` is not 0 (EE), 1 (TS) or 2 (a taught behaviour)"))),
            };
            let mut distance = [0.0; N_SENSORS];
            let mut colour = [0.0; N_SENSORS];
            for i in 0..N_SENSORS {
                let d = num(2 + i)?;
                if !(0.0..=1.0).contains(&d) {
                    return Err(bad(2 + i, format!("{d} is outside [0, 1]")));
                }
                distance[i] = d;
                let c = num(2 + N_SENSORS + i)?;
                if ![-1.0, 0.0, 1.0].contains(&c) {
                    return Err(bad(2 + N_SENSORS + i, format!("{c} is not a colour code (-1, 0, 1)")));
                }
                colour[i] = c;
            }
            let base = 2 + 2 * N_SENSORS;
            samples.push(Sample {
                step,
                behavior,
                distance,
                colour,
                turn_deg: num(base)?,
                x: num(base + 1)?,
                y: num(base + 2)?,
                heading_deg: num(base + 3)?,
                captured: flag(base + 4)?,
                collided: flag(base + 5)?,
            });
        }
        if samples.is_empty() {
            return Err(DatasetError::Empty { file: file.into() });
        }
        Ok(Dataset { samples })
    }

    /// FNV-1a of the CSV text: identifies the data a model was trained on.
    pub fn hash_hex(&self) -> String {
        let mut h = Fnv1a::default();
        h.write(self.to_csv().as_bytes());
        h.hex()
    }
}
