//! TODO(issue 7): error against run time, stability table.
