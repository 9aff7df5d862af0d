//! Integration tests of the solvers on problems with known solutions.
