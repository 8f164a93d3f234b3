//! File-level operators: `ConvertSTLToVTK`, `copyFile`.

use std::path::{Component, Path};

use msml_core::{codes, operator_params, register_operator, Operator, OperatorError, OperatorParams, TaskContext};
use msml_geom::io::{read_surface, write_surface, WriteOptions};

use crate::geom_err;

/// `ConvertSTLToVTK`: `STLMesh` → `VTKMesh` (legacy VTK polydata, vertices welded by the STL reader).
#[derive(Default)]
pub struct ConvertStlToVtk;

impl Operator for ConvertStlToVtk {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let path = ctx.input_path("STLMesh")?.to_path_buf();
        let s = read_surface(&path).map_err(|e| geom_err(&path, e))?;
        ctx.info(&format!("{} triangles, {} points", s.triangles.len(), s.points.len()));
        let out = ctx.output_path("VTKMesh")?;
        write_surface(&out, &s, &WriteOptions::default()).map_err(|e| geom_err(&out, e))
    }
}
register_operator!(
    "ConvertSTLToVTK",
    "1.0.0",
    ConvertStlToVtk,
    alphabet = include_str!("../alphabet/ConvertSTLToVTK.xml")
);

operator_params! {
    /// Parameters of [`CopyFile`].
    pub struct CopyFileParams {
        /// `filename_out` is relative to the output folder (the only mode: a destination outside is refused).
        working_directory: bool = "working_directory" or true,
    }
}

/// The destination of a copy, relative to the output folder: a plain relative path without `..`, or an absolute
/// path inside the output folder.
fn destination(out_dir: &Path, given: &Path) -> Result<std::path::PathBuf, OperatorError> {
    let refuse = || {
        OperatorError::domain(
            codes::E955,
            format!("`filename_out` = `{}` is outside the output folder `{}`", given.display(), out_dir.display()),
        )
    };
    let rel = match given.strip_prefix(out_dir) {
        Ok(r) => r.to_path_buf(),
        Err(_) if given.is_relative() => given.to_path_buf(),
        Err(_) => return Err(refuse()),
    };
    if rel.as_os_str().is_empty() || rel.components().any(|c| !matches!(c, Component::Normal(_))) {
        return Err(refuse());
    }
    Ok(rel)
}

/// `copyFile`: copies `filename_in` to `filename_out` inside the output folder (byte for byte).
#[derive(Default)]
pub struct CopyFile;

impl Operator for CopyFile {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = CopyFileParams::read(ctx)?;
        if !p.working_directory {
            return Err(OperatorError::domain(
                codes::E955,
                "`working_directory` = false would write outside the output folder; this engine always copies into it",
            ));
        }
        let src = ctx.input_path("filename_in")?.to_path_buf();
        let given = std::path::PathBuf::from(ctx.input_str("filename_out")?.trim());
        let rel = destination(ctx.out_dir(), &given)?;
        let name = rel.to_string_lossy().into_owned();
        let staged = ctx.side_file(&name)?;
        if let Some(d) = staged.parent() {
            std::fs::create_dir_all(d).map_err(|e| OperatorError::file(d, e))?;
        }
        std::fs::copy(&src, &staged).map_err(|e| OperatorError::file(&src, e))?;
        ctx.info(&format!("copied {} to {name}", src.display()));
        Ok(())
    }
}
register_operator!(
    "copyFile",
    "1.0.0",
    CopyFile,
    alphabet = include_str!("../alphabet/copyFile.xml"),
    params = CopyFileParams
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::run_op;
    use msml_core::Value;

    #[test]
    fn stl_to_vtk_keeps_the_triangles() {
        let d = tempfile::tempdir().unwrap();
        let stl = d.path().join("t.stl");
        std::fs::write(
            &stl,
            "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n\
             facet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
        )
        .unwrap();
        let vtk = d.path().join("t.vtk");
        run_op(&ConvertStlToVtk, d.path(), &[("STLMesh", Value::File(stl))], &[], &[("VTKMesh", vtk.clone())]).unwrap();
        let s = read_surface(&vtk).unwrap();
        assert_eq!((s.points.len(), s.triangles.len()), (4, 2), "welded");
        assert!((msml_geom::topology::surface_area(&s) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn copies_stay_in_the_output_folder() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        std::fs::create_dir(&out).unwrap();
        let src = d.path().join("a.vtk");
        std::fs::write(&src, b"# vtk DataFile Version 3.0\n").unwrap();
        let ok = |dest: std::path::PathBuf| {
            run_op(
                &CopyFile,
                &out,
                &[("filename_in", Value::File(src.clone())), ("filename_out", Value::Str(dest.display().to_string()))],
                &[],
                &[],
            )
        };
        ok("copies/b.vtk".into()).unwrap();
        assert_eq!(std::fs::read(out.join("copies/b.vtk")).unwrap(), std::fs::read(&src).unwrap());
        ok(out.join("c.vtk")).unwrap();
        assert!(out.join("c.vtk").is_file());
        let e = ok("/etc/passwd.vtk".into()).unwrap_err().to_string();
        assert!(e.starts_with("E955"), "{e}");
        let e = ok("../x.vtk".into()).unwrap_err().to_string();
        assert!(e.starts_with("E955"), "{e}");
        let e = ok(d.path().join("elsewhere.vtk")).unwrap_err().to_string();
        assert!(e.starts_with("E955"), "{e}");
    }
}
