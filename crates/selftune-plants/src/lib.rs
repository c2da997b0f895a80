//! The double-winded induction generator reference plant and simple plants (ARX, first order plus dead time, DC motor).
#![forbid(unsafe_code)]
#![deny(missing_docs)]
