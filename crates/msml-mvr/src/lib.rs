//! msml-mvr (under construction).
