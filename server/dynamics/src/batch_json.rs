//! The JSON batch format of `torqued eval` and `torquectl eval`.
//!
//! Input: `{"q": [[..], ..], "qd": [[..], ..], "qdd": [[..], ..], "tau": [[..], ..]}`, one row
//! per configuration (rad or m, rad/s or m/s, rad/s² or m/s², N·m or N), columns in the model's
//! dof order — or, with `"joints": \[names\]`, in the order those names give (every joint of
//! the model exactly once). Each operation reads its fields (`Operation::input_fields`): q for
//! gravity and M; q, qd for nle; q, qd, qdd for rnea; q, qd, tau for forward. A batch needs at
//! least one configuration. A model with a free-flyer root joint takes its base first in every
//! row, outside `"joints"`: q rows have 7 more values ([x, y, z, qx, qy, qz, qw], the base
//! in the world, unit quaternion scalar last), q̇, q̈ and τ rows 6 more ([linear, angular] in
//! the base frame); its output rows (and M's rows and columns) have the base's 6 first, and
//! the output says `"root_joint": "free-flyer"`.
//! Output: `{"model": NAME, "joints": \[names\], KEY: [..]}` with KEY `tau` (N·m or N: rnea,
//! gravity, nle), `qdd` (forward) or `M` (one dof × dof matrix per configuration, as rows;
//! kg·m², kg·m or kg), in the order of `joints`: the input's when it named its joints, the
//! model's otherwise.

use serde_json::Value;

use crate::model::RootJoint;
use crate::operation::Operation;

/// Every input field a batch may carry, and what the operations read: `q`, `qd`, `qdd`, `tau`.
const INPUT_FIELDS: [&str; 4] = ["q", "qd", "qdd", "tau"];

/// A parsed batch, flat and row-major in the model's dof order: configuration k's q is
/// `q[k*nq..(k+1)*nq]`, its q̇ `qd[k*nv..(k+1)*nv]`. A field the operation does not read is
/// empty.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchInput {
    /// Configurations.
    pub count: usize,
    /// Positions (rad, m), count × dof, model order.
    pub q: Vec<f64>,
    /// Velocities (rad/s, m/s), count × dof.
    pub qd: Vec<f64>,
    /// Accelerations (rad/s², m/s²), count × dof (inverse dynamics).
    pub qdd: Vec<f64>,
    /// Joint torques and forces (N·m, N), count × dof (forward dynamics).
    pub tau: Vec<f64>,
    /// When the input named its joints: the model's dof index of each input column.
    pub columns: Option<Vec<usize>>,
}

impl BatchInput {
    fn field(&self, name: &str) -> &[f64] {
        match name {
            "q" => &self.q,
            "qd" => &self.qd,
            "qdd" => &self.qdd,
            _ => &self.tau,
        }
    }

    /// Writes the batch in the wire layout (the operation's fields one after another per
    /// configuration, e.g. `[q | q̇ | q̈]`) into `wire`, which must hold `count · stride` values.
    pub fn write_wire(&self, op: Operation, nq: usize, nv: usize, wire: &mut [f64]) {
        let stride = op.input_stride(nq, nv);
        for (k, config) in wire
            .chunks_exact_mut(stride.max(1))
            .take(self.count)
            .enumerate()
        {
            for (f, name) in op.input_fields().iter().enumerate() {
                let width = if f == 0 { nq } else { nv };
                config[op.input_field(f, nq, nv)]
                    .copy_from_slice(&self.field(name)[k * width..(k + 1) * width]);
            }
        }
    }
}

/// Reads the input's `"joints"`, if any: the model's dof index of each column.
fn column_order(value: Option<&Value>, joints: &[&str]) -> Result<Option<Vec<usize>>, String> {
    let Some(value) = value else {
        return Ok(None);
    };
    let names = value
        .as_array()
        .ok_or("\"joints\" must be an array of joint names")?;
    let mut columns = Vec::with_capacity(names.len());
    for (c, name) in names.iter().enumerate() {
        let name = name
            .as_str()
            .ok_or_else(|| format!("joints[{c}] must be a joint name (a string)"))?;
        let index = joints.iter().position(|j| *j == name).ok_or_else(|| {
            format!(
                "joints[{c}]: the model has no joint '{name}' (its joints: {})",
                joints.join(", ")
            )
        })?;
        if columns.contains(&index) {
            return Err(format!("joints[{c}]: joint '{name}' is named twice"));
        }
        columns.push(index);
    }
    let missing: Vec<&str> = (0..joints.len())
        .filter(|i| !columns.contains(i))
        .map(|i| joints[i])
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "\"joints\" must name every joint of the model; missing: {}",
            missing.join(", ")
        ));
    }
    Ok(Some(columns))
}

/// Parses and checks a batch for a model whose joints, in dof order, are `joints` and whose
/// root joint is `root_joint`; errors name the row and field at fault.
pub fn parse_batch(
    text: &str,
    op: Operation,
    joints: &[&str],
    root_joint: RootJoint,
) -> Result<BatchInput, String> {
    let n_joints = joints.len();
    let value: Value = serde_json::from_str(text).map_err(|e| format!("input is not JSON: {e}"))?;
    let object = value
        .as_object()
        .ok_or("input must be a JSON object with a \"q\" array")?;
    if let Some(key) = object
        .keys()
        .find(|k| k.as_str() != "joints" && !INPUT_FIELDS.contains(&k.as_str()))
    {
        return Err(format!(
            "unknown field \"{key}\" (expected \"q\", \"qd\", \"qdd\", \"tau\", \"joints\")"
        ));
    }
    let columns = column_order(object.get("joints"), joints)?;
    let fields = op.input_fields();
    let mut flat: Vec<Vec<f64>> = Vec::new();
    let mut count = None;
    for &field in fields {
        let rows = object
            .get(field)
            .ok_or_else(|| format!("missing field \"{field}\""))?
            .as_array()
            .ok_or_else(|| format!("\"{field}\" must be an array of rows"))?;
        match count {
            None => count = Some(rows.len()),
            Some(c) if c != rows.len() => {
                return Err(format!(
                    "\"{field}\" has {} rows but \"q\" has {c}",
                    rows.len()
                ))
            }
            _ => {}
        }
        let base = if field == "q" {
            root_joint.configuration_len()
        } else {
            root_joint.velocity_len()
        };
        let width = base + n_joints;
        let mut values = Vec::with_capacity(rows.len() * width);
        for (r, row) in rows.iter().enumerate() {
            let row = row
                .as_array()
                .ok_or_else(|| format!("{field}[{r}] must be an array of numbers"))?;
            if row.len() != width {
                return Err(match (root_joint, field) {
                    (RootJoint::Fixed, _) => format!(
                        "{field}[{r}] has {} values, the model has {width} degrees of freedom",
                        row.len()
                    ),
                    (RootJoint::FreeFlyer, "q") => format!(
                        "{field}[{r}] has {} values; the model floats (free-flyer), so q rows \
                         have {width}: the base's [x, y, z, qx, qy, qz, qw] (position in the \
                         world, unit quaternion, scalar last), then the {n_joints} joints",
                        row.len()
                    ),
                    _ => format!(
                        "{field}[{r}] has {} values; the model floats (free-flyer), so {field} \
                         rows have {width}: the base's [linear, angular] (base frame), then \
                         the {n_joints} joints",
                        row.len()
                    ),
                });
            }
            let start = values.len();
            values.resize(start + width, 0.0);
            for (j, x) in row.iter().enumerate() {
                let at = if j < base {
                    j
                } else {
                    base + columns.as_ref().map_or(j - base, |c| c[j - base])
                };
                match x.as_f64() {
                    Some(x) if x.is_finite() => values[start + at] = x,
                    _ => return Err(format!("{field}[{r}][{j}] is not a finite number: {x}")),
                }
            }
        }
        flat.push(values);
    }
    let count = count.unwrap_or(0);
    if count == 0 {
        return Err("the input has no configuration (\"q\" is empty)".into());
    }
    let mut input = BatchInput {
        count,
        q: Vec::new(),
        qd: Vec::new(),
        qdd: Vec::new(),
        tau: Vec::new(),
        columns,
    };
    for (&field, values) in fields.iter().zip(flat) {
        match field {
            "q" => input.q = values,
            "qd" => input.qd = values,
            "qdd" => input.qdd = values,
            _ => input.tau = values,
        }
    }
    Ok(input)
}

/// Serializes results as the output document `{"model", "joints", KEY: rows}` with KEY the
/// operation's output key (`tau`, `qdd`: one row of dof values per configuration; `M`: one
/// dof × dof matrix, as rows, per configuration). Columns (and M's rows) are in the model's dof
/// order (`joints`); with `columns` (the input named its joints) in the input's order instead.
/// One line per configuration, or per row of M.
pub fn format_output(
    model: &str,
    joints: Vec<&str>,
    root_joint: RootJoint,
    op: Operation,
    results: &[f64],
    columns: Option<&[usize]>,
) -> String {
    let base = root_joint.velocity_len();
    let dof = base + joints.len();
    // The base's entries first, then the joints in the input's order (or the model's).
    let order: Vec<usize> = (0..base)
        .chain(match columns {
            Some(columns) => columns.iter().map(|c| base + c).collect::<Vec<_>>(),
            None => (base..dof).collect(),
        })
        .collect();
    let stride = op.output_stride(dof);
    let number = |v: f64| Value::from(v).to_string();
    let vector = |values: Vec<f64>| {
        let values: Vec<String> = values.into_iter().map(number).collect();
        format!("[{}]", values.join(", "))
    };
    // One line per configuration (τ, q̈) or per matrix row (M), so that a person can read it;
    // still one JSON object.
    let rows: Vec<String> = if dof == 0 {
        Vec::new()
    } else {
        results
            .chunks(stride)
            .map(|result| match op {
                Operation::MassMatrix => {
                    let rows: Vec<String> = order
                        .iter()
                        .map(|&r| vector(order.iter().map(|&c| result[r * dof + c]).collect()))
                        .collect();
                    format!("  [\n    {}\n  ]", rows.join(",\n    "))
                }
                _ => format!("  {}", vector(order.iter().map(|&i| result[i]).collect())),
            })
            .collect()
    };
    let names: Vec<&str> = order[base..].iter().map(|&i| joints[i - base]).collect();
    let root = match root_joint {
        RootJoint::Fixed => String::new(),
        RootJoint::FreeFlyer => ", \"root_joint\": \"free-flyer\"".to_string(),
    };
    format!(
        "{{\"model\": {}{root}, \"joints\": {},\n\"{}\": [\n{}\n]}}",
        Value::from(model),
        Value::from(names),
        op.output_key(),
        rows.join(",\n")
    )
}

/// Reads a file, or standard input for `-`.
pub fn read_input(path: &str) -> std::io::Result<String> {
    if path == "-" {
        std::io::read_to_string(std::io::stdin())
    } else {
        std::fs::read_to_string(path)
    }
}

/// Writes a file, or standard output for `-` (with a trailing newline).
pub fn write_output(path: &str, text: &str) -> std::io::Result<()> {
    if path == "-" {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        out.write_all(b"\n")
    } else {
        std::fs::write(path, format!("{text}\n"))
    }
}

/// What a kinematics answer holds, for [`format_kinematics`].
#[derive(Debug, Clone, Copy)]
pub enum KinematicsOutput<'a> {
    /// Placements of these links: 12 values each per configuration (R row-major, p).
    Frames(&'a [&'a str]),
    /// One link's frame Jacobian in a reference frame: 6 × dof per configuration.
    Jacobian {
        /// The link.
        link: &'a str,
        /// `world`, `local` or `local-world-aligned`.
        reference: &'a str,
    },
    /// The centre of mass and its Jacobian: 3 + 3 × dof per configuration.
    CenterOfMass,
}

/// Serializes kinematics results (`dof` degrees of freedom, configuration-major) as
/// `{"model", "frames": {link: [{"R": [9, row-major], "p": [3]} per configuration]}}`,
/// `{"model", "link", "reference", "J": [[6·dof, row-major] per configuration]}` or
/// `{"model", "com": [[3] …], "Jcom": [[3·dof, row-major] …]}`; m, and per unit of q̇ m/s and
/// rad/s. One line per configuration.
pub fn format_kinematics(
    model: &str,
    what: KinematicsOutput<'_>,
    dof: usize,
    results: &[f64],
) -> String {
    let vector = |values: &[f64]| Value::from(values.to_vec()).to_string();
    let lines = |rows: Vec<String>| format!("[\n  {}\n]", rows.join(",\n  "));
    let model = Value::from(model);
    match what {
        KinematicsOutput::Frames(links) => {
            let stride = 12 * links.len();
            let per_link: Vec<String> = links
                .iter()
                .enumerate()
                .map(|(k, link)| {
                    let rows = results
                        .chunks(stride.max(1))
                        .map(|config| {
                            let values = &config[12 * k..12 * k + 12];
                            format!(
                                "{{\"R\": {}, \"p\": {}}}",
                                vector(&values[..9]),
                                vector(&values[9..])
                            )
                        })
                        .collect();
                    format!("{}: {}", Value::from(*link), lines(rows))
                })
                .collect();
            format!(
                "{{\"model\": {model}, \"frames\": {{\n{}\n}}}}",
                per_link.join(",\n")
            )
        }
        KinematicsOutput::Jacobian { link, reference } => {
            let rows = results.chunks(6 * dof.max(1)).map(vector).collect();
            format!(
                "{{\"model\": {model}, \"link\": {}, \"reference\": {}, \"J\": {}}}",
                Value::from(link),
                Value::from(reference),
                lines(rows)
            )
        }
        KinematicsOutput::CenterOfMass => {
            let stride = 3 + 3 * dof;
            let com = results.chunks(stride).map(|c| vector(&c[..3])).collect();
            let jacobian = results.chunks(stride).map(|c| vector(&c[3..])).collect();
            format!(
                "{{\"model\": {model}, \"com\": {},\n\"Jcom\": {}}}",
                lines(com),
                lines(jacobian)
            )
        }
    }
}
