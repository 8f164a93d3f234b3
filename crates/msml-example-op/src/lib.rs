//! msml-example-op (under construction).
