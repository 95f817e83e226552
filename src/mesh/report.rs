//! The mesh report.
