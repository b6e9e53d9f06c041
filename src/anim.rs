//! TODO(issue 6): frame loop, resume, GIF assembly.
