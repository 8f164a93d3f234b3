//! msml-meshing (under construction).
