//! The JSON batch format of `torqued eval` and `torquectl eval`.
//!
//! Input: `{"q": [[..], ..], "qd": [[..], ..], "qdd": [[..], ..]}`, one row per configuration
//! (rad or m, rad/s or m/s, rad/s² or m/s²), columns in the model's dof order — or, with
//! `"joints": \[names\]`, in the order those names give (every joint of the model exactly once).
//! `qd`/`qdd` are not read for gravity. A batch needs at least one configuration.
//! Output: `{"model": NAME, "joints": \[names\], "tau": [[..], ..]}` (N·m or N), columns in the
//! order of `joints`: the input's order when it named its joints, the model's otherwise.

use serde::Serialize;
use serde_json::Value;

use crate::operation::Operation;

/// A parsed batch, flat and row-major in the model's dof order: configuration k's q is
/// `q[k*dof..(k+1)*dof]`.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchInput {
    /// Configurations.
    pub count: usize,
    /// Positions, count × dof, model order.
    pub q: Vec<f64>,
    /// Velocities, count × dof (empty for gravity).
    pub qd: Vec<f64>,
    /// Accelerations, count × dof (empty for gravity).
    pub qdd: Vec<f64>,
    /// When the input named its joints: the model's dof index of each input column.
    pub columns: Option<Vec<usize>>,
}

impl BatchInput {
    /// Writes the batch in the wire layout (`[q | q̇ | q̈]` or `[q]` per configuration) into `wire`,
    /// which must hold `count · stride` values.
    pub fn write_wire(&self, op: Operation, dof: usize, wire: &mut [f64]) {
        let stride = op.input_stride(dof);
        for (k, config) in wire
            .chunks_exact_mut(stride.max(1))
            .take(self.count)
            .enumerate()
        {
            let row = k * dof..(k + 1) * dof;
            config[..dof].copy_from_slice(&self.q[row.clone()]);
            if op == Operation::InverseDynamics {
                config[dof..2 * dof].copy_from_slice(&self.qd[row.clone()]);
                config[2 * dof..].copy_from_slice(&self.qdd[row]);
            }
        }
    }
}

#[derive(Debug, Serialize)]
/// The output document of `eval`.
pub struct BatchOutput<'a> {
    /// The model's name.
    pub model: &'a str,
    /// The joints, in the order of `tau`'s columns.
    pub joints: Vec<&'a str>,
    /// τ per configuration (N·m or N).
    pub tau: Vec<Vec<f64>>,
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

/// Parses and checks a batch for a model whose joints, in dof order, are `joints`; errors name
/// the row and field at fault.
pub fn parse_batch(text: &str, op: Operation, joints: &[&str]) -> Result<BatchInput, String> {
    let dof = joints.len();
    let value: Value = serde_json::from_str(text).map_err(|e| format!("input is not JSON: {e}"))?;
    let object = value
        .as_object()
        .ok_or("input must be a JSON object with a \"q\" array")?;
    let known: &[&str] = &["q", "qd", "qdd", "joints"];
    if let Some(key) = object.keys().find(|k| !known.contains(&k.as_str())) {
        return Err(format!(
            "unknown field \"{key}\" (expected \"q\", \"qd\", \"qdd\", \"joints\")"
        ));
    }
    let columns = column_order(object.get("joints"), joints)?;
    let fields: &[&'static str] = match op {
        Operation::InverseDynamics => &["q", "qd", "qdd"],
        Operation::Gravity => &["q"],
    };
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
        let mut values = Vec::with_capacity(rows.len() * dof);
        for (r, row) in rows.iter().enumerate() {
            let row = row
                .as_array()
                .ok_or_else(|| format!("{field}[{r}] must be an array of numbers"))?;
            if row.len() != dof {
                return Err(format!(
                    "{field}[{r}] has {} values, the model has {dof} degrees of freedom",
                    row.len()
                ));
            }
            let start = values.len();
            values.resize(start + dof, 0.0);
            for (j, x) in row.iter().enumerate() {
                let at = columns.as_ref().map_or(j, |c| c[j]);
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
    let mut flat = flat.into_iter();
    let q = flat.next().unwrap_or_default();
    let qd = flat.next().unwrap_or_default();
    let qdd = flat.next().unwrap_or_default();
    Ok(BatchInput {
        count,
        q,
        qd,
        qdd,
        columns,
    })
}

/// Serializes results as the output document: `tau` is in the model's dof order (`joints`);
/// with `columns` (the input named its joints) the output follows the input's order instead.
pub fn format_output(
    model: &str,
    joints: Vec<&str>,
    tau: &[f64],
    columns: Option<&[usize]>,
) -> String {
    let dof = joints.len();
    let rows: Vec<Vec<f64>> = if dof == 0 {
        Vec::new()
    } else {
        tau.chunks(dof)
            .map(|row| match columns {
                Some(columns) => columns.iter().map(|&i| row[i]).collect(),
                None => row.to_vec(),
            })
            .collect()
    };
    let joints = match columns {
        Some(columns) => columns.iter().map(|&i| joints[i]).collect(),
        None => joints,
    };
    let out = BatchOutput {
        model,
        joints,
        tau: rows,
    };
    serde_json::to_string(&out).expect("plain data serializes")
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
