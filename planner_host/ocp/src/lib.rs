//! Structure-exploiting solver for optimal-control QPs (stagewise dynamics, costs, inequalities).
#![warn(missing_docs)]
