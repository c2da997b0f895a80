//! Recursive least squares with forgetting and its robust variants, Kalman and gradient estimators, and batch least squares, on faer.
#![forbid(unsafe_code)]
#![deny(missing_docs)]
