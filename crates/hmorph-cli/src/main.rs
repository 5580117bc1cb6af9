//! The `hmorph` command.

fn main() {}
