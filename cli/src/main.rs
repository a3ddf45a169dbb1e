//! The `meshcolors` command.
fn main() {}
