//! msml-post (under construction).
