//! msml-fem (under construction).
