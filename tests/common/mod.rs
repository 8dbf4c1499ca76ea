//! Shared helpers of the server tests: a server started in the test process, and
//! `graspd serve` as a child process.
#![allow(dead_code)]

pub mod in_process;
pub mod process;
