//! msml-hiflow3 (under construction).
