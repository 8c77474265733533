//! Results for people: numbers in one readable fixed-point format, with units, and standard
//! output that ends the program quietly (status 0) when its reader has gone away
//! (`torqued … | head -1`) instead of panicking.

use std::io::Write;

/// Formats a column of numbers for people: fixed point, with as many decimals as give the
/// largest magnitude six significant digits (at least one, at most nine), so that the column
/// aligns on its decimal point when right-aligned.
pub fn fixed_column(values: &[f64]) -> Vec<String> {
    let largest = values
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let integer_digits = if largest >= 1.0 {
        largest.log10().floor() as i32 + 1
    } else {
        1
    };
    let decimals = (6 - integer_digits).clamp(1, 9) as usize;
    values.iter().map(|v| format!("{v:.decimals$}")).collect()
}

/// Whether a dof of this type moves along a line: a prismatic joint, or a free-flyer's linear
/// dofs (`base-linear`; its angular ones are `base-angular`).
fn slides(joint_type: &str) -> bool {
    matches!(joint_type, "prismatic" | "base-linear")
}

/// The unit of a generalised force for a joint type (a slide → N, otherwise N·m).
pub fn force_unit(joint_type: &str) -> &'static str {
    if slides(joint_type) {
        "N"
    } else {
        "N·m"
    }
}

/// `values` as a table of joint, type, value and unit (one line per joint, a header first),
/// the value column headed `label`.
pub fn joint_table(label: &str, joints: &[(&str, &str)], values: &[f64]) -> String {
    joint_table_in(label, joints, values, force_unit)
}

/// [`joint_table`] of accelerations q̈ (rad/s², m/s² for prismatic joints).
pub fn acceleration_table(label: &str, joints: &[(&str, &str)], values: &[f64]) -> String {
    joint_table_in(label, joints, values, |kind| {
        if slides(kind) {
            "m/s²"
        } else {
            "rad/s²"
        }
    })
}

fn joint_table_in(
    label: &str,
    joints: &[(&str, &str)],
    values: &[f64],
    unit: fn(&str) -> &'static str,
) -> String {
    let name_width = joints
        .iter()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(5)
        .max(5);
    let numbers = fixed_column(values);
    let width = numbers
        .iter()
        .map(String::len)
        .max()
        .unwrap_or(0)
        .max(label.len());
    let mut text = format!(
        "{:<name_width$}  {:<10}  {:>width$}  unit\n",
        "joint", "type", label
    );
    for ((name, kind), number) in joints.iter().zip(&numbers) {
        text.push_str(&format!(
            "{name:<name_width$}  {kind:<10}  {number:>width$}  {}\n",
            unit(kind)
        ));
    }
    text
}

/// Writes one line to standard output; exits with status 0 if the reader has gone away.
pub fn line(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(error) = out
        .write_fmt(args)
        .and_then(|_| out.write_all(b"\n"))
        .and_then(|_| out.flush())
    {
        exit_on_write_error(&error);
    }
}

/// What a failed write to standard output does: a closed pipe is a normal end (status 0),
/// anything else an error (status 1).
pub fn exit_on_write_error(error: &std::io::Error) -> ! {
    if error.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    eprintln!("cannot write to standard output: {error}");
    std::process::exit(1);
}

/// Whether an error (with its sources) is a closed standard output.
pub fn is_broken_pipe(error: &(dyn std::error::Error + 'static)) -> bool {
    let mut current = Some(error);
    while let Some(e) = current {
        if let Some(io) = e.downcast_ref::<std::io::Error>() {
            if io.kind() == std::io::ErrorKind::BrokenPipe {
                return true;
            }
        }
        current = e.source();
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_align_on_six_significant_digits_of_the_largest() {
        assert_eq!(
            fixed_column(&[-27.08498677, 0.5, 1e-4]),
            ["-27.0850", "0.5000", "0.0001"]
        );
        assert_eq!(fixed_column(&[0.001234567]), ["0.00123"]);
        assert_eq!(fixed_column(&[123456789.0]), ["123456789.0"]);
        assert_eq!(fixed_column(&[0.0, 0.0]), ["0.00000", "0.00000"]);
    }
}
