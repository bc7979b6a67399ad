//! Recorded demonstrations: one row a step, with the sensors the teacher
//! saw, the behaviour input, the teacher's turn and where the robot was.
//!
//! CSV columns: `step,behavior,d0..d16,c0..c16,turn,x,y,heading,captured,collided,blocked,contact`
//! where `turn` and `heading` are degrees, `x, y` the pose at which the sensors
//! were read, `captured, collided` (0/1) what executing `turn` did, and
//! `blocked, contact` the touch sensor then (`robot::Touch`: consecutive
//! blocked steps, and the contact's side, -1, 0 or 1). Files written before
//! the touch columns (which end at `collided`) still load, with the touch
//! sensor at 0.

use crate::robot::{Touch, N_SENSORS};
use crate::Fnv1a;
use std::path::Path;

mod fields;
mod numbers;
use fields::{parse_f64, push_code, push_fixed6, push_u64, split_commas};
pub use numbers::{NumbersError, SAMPLE_NUMBERS};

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
    /// The touch sensor when the sensors were read.
    pub touch: Touch,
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
    format!("{},blocked,contact", header_before_touch())
}

/// The header of files written before the touch columns.
fn header_before_touch() -> String {
    let names = crate::inputs::input_names();
    format!("step,behavior,{},turn,x,y,heading,captured,collided", names[..2 * N_SENSORS].join(","))
}

const N_COLUMNS: usize = 2 + 2 * N_SENSORS + 8;

fn column_name(k: usize) -> String {
    match k {
        0 => "step".into(),
        1 => "behavior".into(),
        k if k < 2 + N_SENSORS => format!("d{}", k - 2),
        k if k < 2 + 2 * N_SENSORS => format!("c{}", k - 2 - N_SENSORS),
        k => ["turn", "x", "y", "heading", "captured", "collided", "blocked", "contact"][k - 2 - 2 * N_SENSORS].into(),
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
            touch: Touch::default(),
        }
    }
}

impl Dataset {
    /// The CSV text (6 decimals for readings, enough for noise of std 0.1).
    pub fn to_csv(&self) -> String {
        let mut out = Vec::with_capacity(self.samples.len() * 300);
        self.csv_pieces(|piece| out.extend_from_slice(piece));
        String::from_utf8(out).expect("the CSV is ASCII")
    }

    /// Hands [`Dataset::to_csv`]'s text to `sink` in pieces (the header,
    /// then row by row), without holding all of it.
    fn csv_pieces(&self, mut sink: impl FnMut(&[u8])) {
        let mut row = header().into_bytes();
        row.push(b'\n');
        sink(&row);
        for s in &self.samples {
            row.clear();
            push_u64(&mut row, s.step);
            row.push(b',');
            push_u64(&mut row, u64::from(s.behavior));
            for &d in &s.distance {
                row.push(b',');
                push_fixed6(&mut row, d);
            }
            for &c in &s.colour {
                row.push(b',');
                push_code(&mut row, c);
            }
            for v in [s.turn_deg, s.x, s.y, s.heading_deg] {
                row.push(b',');
                push_fixed6(&mut row, v);
            }
            row.extend_from_slice(if s.captured { b",1" } else { b",0" });
            row.extend_from_slice(if s.collided { b",1" } else { b",0" });
            row.push(b',');
            push_u64(&mut row, u64::from(s.touch.blocked_steps));
            row.extend_from_slice(if s.touch.side < 0 { b",-" } else { b"," });
            push_u64(&mut row, u64::from(s.touch.side.unsigned_abs()));
            row.push(b'\n');
            sink(&row);
        }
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
        let columns = match lines.next().map(str::trim) {
            Some(h) if h == expected => N_COLUMNS,
            Some(h) if h == header_before_touch() => N_COLUMNS - 2,
            _ => return Err(DatasetError::Header { file: file.into(), expected }),
        };
        let mut samples: Vec<Sample> = Vec::new();
        let mut fields: Vec<&str> = Vec::with_capacity(N_COLUMNS);
        for (n, line) in lines.enumerate() {
            let line_no = n + 2;
            if line.trim().is_empty() {
                continue;
            }
            split_commas(line, &mut fields);
            if fields.len() != columns {
                return Err(DatasetError::FieldCount {
                    file: file.into(),
                    line: line_no,
                    expected: columns,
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
                let v = parse_f64(fields[k].trim()).map_err(|e| bad(k, format!("`{}`: {e}", fields[k])))?;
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
            let touch = if columns == N_COLUMNS {
                let k = base + 6;
                let blocked_steps =
                    fields[k].trim().parse::<u32>().map_err(|e| bad(k, format!("`{}`: {e}", fields[k])))?;
                let side = match fields[k + 1].trim() {
                    "0" => 0,
                    "1" => 1,
                    "-1" => -1,
                    other => return Err(bad(k + 1, format!("`{other}` is not -1, 0 or 1"))),
                };
                if (blocked_steps == 0) != (side == 0) {
                    return Err(bad(
                        k + 1,
                        format!("side {side} with {blocked_steps} blocked steps (0 exactly when not blocked)"),
                    ));
                }
                // The streak's first side, as the world kept it: a row that
                // goes on the row before's streak is that sensor blocked again
                // (`Touch::blocked_again`, the world's own step); any other
                // row starts its streak.
                match samples.last() {
                    Some(prev)
                        if blocked_steps > 1
                            && prev.step + 1 == step
                            && prev.behavior == behavior
                            && prev.touch.blocked_steps + 1 == blocked_steps =>
                    {
                        prev.touch.blocked_again(side)
                    }
                    _ => Touch { blocked_steps, side, streak_side: side },
                }
            } else {
                Touch::default()
            };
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
                touch,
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
        self.csv_pieces(|piece| h.write(piece));
        h.hex()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use std::fmt::Write as _;

    /// `count` samples with every field varied: random readings and pose,
    /// all three behaviours, both flags, and one-step touch streaks on both
    /// sides (for the tests of the dataset's codings).
    pub(super) fn varied_samples(count: u64, seed: u64) -> Vec<Sample> {
        let mut rng = Rng::seed_from_u64(seed);
        (0..count)
            .map(|t| Sample {
                step: t,
                behavior: (t % 3) as u8,
                distance: std::array::from_fn(|_| rng.uniform()),
                colour: std::array::from_fn(|_| [-1.0, 0.0, 1.0][(rng.next_u64() % 3) as usize]),
                turn_deg: 30.0 * rng.uniform() - 15.0,
                x: 800.0 * rng.uniform(),
                y: -800.0 * rng.uniform(),
                heading_deg: 360.0 * rng.uniform() - 180.0,
                captured: t % 7 == 0,
                collided: t % 5 == 0,
                touch: if t % 4 == 0 {
                    let side = [-1, 1][t as usize % 8 / 4];
                    Touch { blocked_steps: t as u32 + 1, side, streak_side: side }
                } else {
                    Touch::default()
                },
            })
            .collect()
    }

    /// The CSV is the one `format!` writes field by field (as it was
    /// written before the fast formatter), so data hashes are unchanged.
    #[test]
    fn csv_rows_are_the_format_rows() {
        let data = Dataset { samples: varied_samples(500, 7) };
        let mut want = header() + "\n";
        for s in &data.samples {
            let _ = write!(want, "{},{}", s.step, s.behavior);
            for d in &s.distance {
                let _ = write!(want, ",{d:.6}");
            }
            for c in &s.colour {
                let _ = write!(want, ",{c}");
            }
            let _ = writeln!(
                want,
                ",{:.6},{:.6},{:.6},{:.6},{},{},{},{}",
                s.turn_deg,
                s.x,
                s.y,
                s.heading_deg,
                u8::from(s.captured),
                u8::from(s.collided),
                s.touch.blocked_steps,
                s.touch.side
            );
        }
        assert_eq!(data.to_csv(), want);
        let mut h = Fnv1a::default();
        h.write(want.as_bytes());
        assert_eq!(data.hash_hex(), h.hex(), "the hash is of the whole text");
        // The touch sensor survives the round trip (the rest is at 6 decimals).
        let back = Dataset::from_csv(&want, "t.csv").unwrap();
        let touches = |d: &Dataset| d.samples.iter().map(|s| s.touch).collect::<Vec<_>>();
        assert_eq!(touches(&back), touches(&data));
        assert!(touches(&back).iter().any(|t| t.side == -1) && touches(&back).iter().any(|t| t.side == 1));
    }

    /// The CSV writes the last step's side; loading carries a streak's first
    /// side along its rows as the world kept it (a streak that the file
    /// enters already blocked starts at its first row), and a gap in the
    /// steps or a new behaviour starts a new streak.
    #[test]
    fn loading_carries_a_streaks_first_side_along_its_rows() {
        // (step, behaviour, blocked steps, last side) and the streak's side.
        let rows = [
            (0, 0, 0, 0, 0),
            (1, 0, 1, 1, 1),
            (2, 0, 2, -1, 1),
            (3, 0, 3, 1, 1),
            (4, 0, 4, -1, 1),
            (5, 0, 0, 0, 0),
            (6, 0, 1, -1, -1),
            (7, 0, 2, 1, -1),
            (9, 0, 4, 1, 1),
            (10, 1, 5, -1, -1),
            (11, 1, 6, 1, -1),
        ];
        let samples = rows
            .iter()
            .map(|&(step, behavior, blocked_steps, side, _)| Sample {
                step,
                behavior,
                distance: [0.5; N_SENSORS],
                colour: [0.0; N_SENSORS],
                turn_deg: 0.0,
                x: 0.0,
                y: 0.0,
                heading_deg: 0.0,
                captured: false,
                collided: false,
                touch: Touch { blocked_steps, side, streak_side: side },
            })
            .collect();
        let back = Dataset::from_csv(&Dataset { samples }.to_csv(), "t.csv").unwrap();
        let got: Vec<(i8, i8)> = back.samples.iter().map(|s| (s.touch.side, s.touch.streak_side)).collect();
        let want: Vec<(i8, i8)> = rows.iter().map(|r| (r.3, r.4)).collect();
        assert_eq!(got, want);
    }

    /// A file from before the touch columns loads with the touch sensor at
    /// 0; a touch column that is not a count, or a side that does not match
    /// the count, is refused by line and column.
    #[test]
    fn files_before_the_touch_columns_load_and_bad_touch_fields_are_named() {
        let row = |touch: &str| {
            let mut r = String::from("3,0");
            r.push_str(&",0.500000".repeat(N_SENSORS));
            r.push_str(&",0".repeat(N_SENSORS));
            r.push_str(",1.000000,2.000000,3.000000,4.000000,0,1");
            r.push_str(touch);
            r
        };
        let old = format!("{}\n{}\n", header_before_touch(), row(""));
        let d = Dataset::from_csv(&old, "old.csv").unwrap();
        assert_eq!(d.samples[0].touch, Touch::default());
        assert!(d.samples[0].collided);
        let new = |touch: &str| Dataset::from_csv(&format!("{}\n{}\n", header(), row(touch)), "new.csv");
        assert_eq!(new(",7,-1").unwrap().samples[0].touch, Touch { blocked_steps: 7, side: -1, streak_side: -1 });
        for (touch, field) in
            [(",x,0", "blocked"), (",-2,0", "blocked"), (",3,2", "contact"), (",3,0", "contact"), (",0,1", "contact")]
        {
            let e = new(touch).unwrap_err().to_string();
            assert!(e.contains("new.csv:2") && e.contains(&format!("field `{field}`")), "{touch}: {e}");
        }
        // The old header with the new row's fields (or the reverse) is a count error.
        let e = Dataset::from_csv(&format!("{}\n{}\n", header_before_touch(), row(",0,0")), "o.csv").unwrap_err();
        assert!(e.to_string().contains("expected 42 fields, found 44"), "{e}");
    }
}
