//! The JSON batch format of `torqued eval` and `torquectl eval`.
//!
//! Input: `{"q": [[..], ..], "qd": [[..], ..], "qdd": [[..], ..]}`, one row per configuration,
//! dofs in the model's order (`qd`/`qdd` are not read for gravity).
//! Output: `{"model": NAME, "joints": [names], "tau": [[..], ..]}`.

use serde::Serialize;
use serde_json::Value;
use torqued_shared::protocol::Operation;

/// Which quantity a batch asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Op {
    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q).
    Rnea,
    /// Gravity torques g(q).
    Gravity,
}

impl Op {
    /// The computation a protocol operation asks for (`None` for echo, which computes nothing).
    pub fn of(operation: Operation) -> Option<Op> {
        match operation {
            Operation::InverseDynamics => Some(Op::Rnea),
            Operation::Gravity => Some(Op::Gravity),
            Operation::Echo => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Op::Rnea => "rnea",
            Op::Gravity => "gravity",
        }
    }
}

impl From<Op> for Operation {
    fn from(op: Op) -> Operation {
        match op {
            Op::Rnea => Operation::InverseDynamics,
            Op::Gravity => Operation::Gravity,
        }
    }
}

/// A parsed batch, flat and row-major: configuration k's q is `q[k*dof..(k+1)*dof]`.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchInput {
    pub count: usize,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

impl BatchInput {
    /// Writes the batch in the wire layout ([q | q̇ | q̈] or [q] per configuration) into `wire`,
    /// which must hold `count · stride` values.
    pub fn write_wire(&self, op: Op, dof: usize, wire: &mut [f64]) {
        let stride = match op {
            Op::Rnea => 3 * dof,
            Op::Gravity => dof,
        };
        for (k, config) in wire
            .chunks_exact_mut(stride.max(1))
            .take(self.count)
            .enumerate()
        {
            let row = k * dof..(k + 1) * dof;
            config[..dof].copy_from_slice(&self.q[row.clone()]);
            if op == Op::Rnea {
                config[dof..2 * dof].copy_from_slice(&self.qd[row.clone()]);
                config[2 * dof..].copy_from_slice(&self.qdd[row]);
            }
        }
    }
}

/// The command-line arguments of `torqued eval` and `torquectl eval`.
#[derive(Debug, Clone, clap::Args)]
pub struct EvalFiles {
    /// Built-in name, path (.urdf, .toml, .json) or NAME=PATH (for torquectl: a served model).
    #[arg(long, value_name = "M")]
    pub model: String,
    /// JSON batch {"q": [[..]], "qd": [[..]], "qdd": [[..]]}; `-` reads standard input.
    #[arg(long, value_name = "IN.json")]
    pub input: String,
    /// Where to write {"model", "joints", "tau"}; `-` writes standard output.
    #[arg(long, value_name = "OUT.json", default_value = "-")]
    pub output: String,
    /// What to compute.
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: Op,
}

#[derive(Debug, Serialize)]
pub struct BatchOutput<'a> {
    pub model: &'a str,
    pub joints: Vec<&'a str>,
    pub tau: Vec<&'a [f64]>,
}

/// Parses and checks a batch; errors name the row and field at fault.
pub fn parse_batch(text: &str, op: Op, dof: usize) -> Result<BatchInput, String> {
    let value: Value = serde_json::from_str(text).map_err(|e| format!("input is not JSON: {e}"))?;
    let object = value
        .as_object()
        .ok_or("input must be a JSON object with a \"q\" array")?;
    let fields: &[&'static str] = match op {
        Op::Rnea => &["q", "qd", "qdd"],
        Op::Gravity => &["q"],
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
            for (j, x) in row.iter().enumerate() {
                match x.as_f64() {
                    Some(x) if x.is_finite() => values.push(x),
                    _ => return Err(format!("{field}[{r}][{j}] is not a finite number: {x}")),
                }
            }
        }
        flat.push(values);
    }
    let count = count.unwrap_or(0);
    let mut flat = flat.into_iter();
    let q = flat.next().unwrap_or_default();
    let qd = flat.next().unwrap_or_default();
    let qdd = flat.next().unwrap_or_default();
    Ok(BatchInput { count, q, qd, qdd })
}

/// Serializes results as the output document.
pub fn format_output(model: &str, joints: Vec<&str>, tau: &[f64], dof: usize) -> String {
    let rows: Vec<&[f64]> = if dof == 0 {
        Vec::new()
    } else {
        tau.chunks(dof).collect()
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
