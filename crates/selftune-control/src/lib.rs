//! Control laws for self-tuning regulators: generalized minimum variance, minimum variance, pole placement, PI, and model analysis.
#![forbid(unsafe_code)]
#![deny(missing_docs)]
