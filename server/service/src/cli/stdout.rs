//! `out!`: `println!` over [`torqued_dynamics::report::line`], which ends the program quietly
//! on a closed pipe.

pub use torqued_dynamics::report::{exit_on_write_error, is_broken_pipe, line};

/// `println!` that ends the program quietly on a closed pipe.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::stdout::line(format_args!($($arg)*))
    };
}
