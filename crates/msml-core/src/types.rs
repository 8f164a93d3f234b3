//! Logical and physical types (docs §3.1, §3.2): the two hierarchies with their aliases, compatibility `a ≤ b`,
//! strict conversion of written values, and converter registration.
//!
//! The tables are data ([`PHYSICAL_TYPES`], [`LOGICAL_TYPES`]); [`TypeTable::build`] checks them (an alias that
//! names two types is refused, the bug that let `vector.string` hijack `ListI` upstream).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::value::Value;

/// A physical type definition: canonical name, parent in the hierarchy, accepted spellings, file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TypeDef {
    /// Canonical name.
    pub name: &'static str,
    /// Parent type (`None` for roots).
    pub parent: Option<&'static str>,
    /// Accepted spellings, the canonical name included.
    pub aliases: &'static [&'static str],
    /// File extension for generated file names (file types only).
    pub ext: Option<&'static str>,
}

const fn t(
    name: &'static str,
    parent: Option<&'static str>,
    aliases: &'static [&'static str],
    ext: Option<&'static str>,
) -> TypeDef {
    TypeDef { name, parent, aliases, ext }
}

/// The physical hierarchy of docs §3.2 (with the evolved `INP`).
pub const PHYSICAL_TYPES: &[TypeDef] = &[
    t("float", None, &["float", "double"], None),
    t("int", None, &["int"], None),
    t("uint", None, &["uint"], None),
    t("str", None, &["str", "string", "s"], None),
    t("bool", None, &["bool"], None),
    t("ListF", None, &["ListF", "vector.float"], None),
    t("ListI", None, &["ListI", "vector.int"], None),
    t("ListUI", None, &["ListUI", "vector.uint"], None),
    t("GenericMesh", None, &["mesh", "GenericMesh"], None),
    t("InFile", None, &["InFile", "file", "NRRD", "nrrd"], Some("dat")),
    t("PNG", Some("InFile"), &["PNG", "png"], Some("png")),
    t("TXT", Some("InFile"), &["TXT", "txt"], Some("txt")),
    t("STL", Some("InFile"), &["STL", "stl"], Some("stl")),
    t("INP", Some("InFile"), &["INP", "inp"], Some("inp")),
    t("ContainerFile", Some("InFile"), &["ContainerFile"], Some("dat")),
    t("VTK", Some("ContainerFile"), &["VTK", "vtk", "file.vtk"], Some("vtk")),
    t("VTU", Some("VTK"), &["VTU", "vtu", "file.vtu"], Some("vtu")),
    t("VTI", Some("VTK"), &["VTI", "vti", "file.vti"], Some("vti")),
    t("VTP", Some("VTK"), &["VTP", "vtp", "file.vtp"], Some("vtp")),
    t("DICOM", Some("ContainerFile"), &["DICOM", "dicom", "dcm"], Some("dcm")),
    t("HDF5", Some("ContainerFile"), &["HDF5", "hdf5", "h5"], Some("h5")),
    t("ctx", Some("ContainerFile"), &["ctx"], Some("ctx")),
    t("vdx", Some("ContainerFile"), &["vdx"], Some("vdx")),
    t("XML", Some("InFile"), &["XML", "xml"], Some("xml")),
    // Not in the original hierarchy: analytics write their metrics as JSON, and a `.dat` name would hide that.
    t("JSON", Some("InFile"), &["JSON", "json"], Some("json")),
];

/// The logical hierarchy of docs §3.1 (`Top` is the root; `top`, `object` and `*` are spellings of it).
pub const LOGICAL_TYPES: &[TypeDef] = &[
    t("Top", None, &["Top", "top", "object", "*"], None),
    t("Index", Some("Top"), &["Index"], None),
    t("Indices", Some("Top"), &["Indices"], None),
    t("IndexSet", Some("Top"), &["IndexSet"], None),
    t("NodeSet", Some("IndexSet"), &["NodeSet"], None),
    t("FaceSet", Some("IndexSet"), &["FaceSet"], None),
    t("ElementSet", Some("IndexSet"), &["ElementSet"], None),
    t("Mesh", Some("Top"), &["Mesh"], None),
    t("VolumeMesh", Some("Mesh"), &["VolumeMesh"], None),
    t("TetrahedralVolume", Some("VolumeMesh"), &["TetrahedralVolume"], None),
    t("HexahedralVolume", Some("VolumeMesh"), &["HexahedralVolume"], None),
    t("QuadraticTetrahedral", Some("VolumeMesh"), &["QuadraticTetrahedral"], None),
    t("SurfaceMesh", Some("Mesh"), &["SurfaceMesh"], None),
    t("TriangularSurface", Some("SurfaceMesh"), &["TriangularSurface"], None),
    t("SquareSurface", Some("SurfaceMesh"), &["SquareSurface"], None),
    t("QuadraticTriangularSurface", Some("SurfaceMesh"), &["QuadraticTriangularSurface"], None),
    t("Image", Some("Top"), &["Image"], None),
    t("Image2D", Some("Image"), &["Image2D"], None),
    t("Image3D", Some("Image"), &["Image3D"], None),
    t("SegmentationImage3D", Some("Image3D"), &["SegmentationImage3D"], None),
    t("VectorImage3D", Some("Image3D"), &["VectorImage3D"], None),
    t("PhysicalQuantities", Some("Top"), &["PhysicalQuantities"], None),
    t("Scalar", Some("PhysicalQuantities"), &["Scalar"], None),
    t("VonMisesStress", Some("Scalar"), &["VonMisesStress"], None),
    t("Vector", Some("PhysicalQuantities"), &["Vector"], None),
    t("Displacement", Some("Vector"), &["Displacement"], None),
    t("Position", Some("Vector"), &["Position"], None),
    t("Force", Some("Vector"), &["Force"], None),
    t("Velocity", Some("Vector"), &["Velocity"], None),
    t("Tensor", Some("PhysicalQuantities"), &["Tensor"], None),
    t("Stress", Some("PhysicalQuantities"), &["Stress"], None),
];

/// A checked type table: alias → canonical name, parent links.
#[derive(Debug, Clone)]
pub struct TypeTable {
    by_alias: BTreeMap<&'static str, usize>,
    defs: Vec<TypeDef>,
}

impl TypeTable {
    /// Build a table, refusing an alias (or canonical name) that names two types and a parent that does not exist.
    pub fn build(defs: &[TypeDef]) -> Result<TypeTable, String> {
        let mut by_alias: BTreeMap<&'static str, usize> = BTreeMap::new();
        for (i, d) in defs.iter().enumerate() {
            for a in d.aliases.iter().chain(std::iter::once(&d.name)) {
                if let Some(&j) = by_alias.get(a) {
                    if j != i {
                        return Err(format!("type alias `{a}` names both `{}` and `{}`", defs[j].name, d.name));
                    }
                }
                by_alias.insert(*a, i);
            }
        }
        for d in defs {
            if let Some(p) = d.parent {
                if !defs.iter().any(|x| x.name == p) {
                    return Err(format!("type `{}` has unknown parent `{p}`", d.name));
                }
            }
        }
        Ok(TypeTable { by_alias, defs: defs.to_vec() })
    }
    /// The canonical definition of a spelling.
    pub fn get(&self, alias: &str) -> Option<&TypeDef> {
        self.by_alias.get(alias).map(|&i| &self.defs[i])
    }
    /// `a` is `b` or a descendant of `b` (canonical names).
    pub fn is_subtype(&self, a: &str, b: &str) -> bool {
        let mut cur = self.get(a);
        let mut guard = 0;
        while let Some(d) = cur {
            if d.name == b {
                return true;
            }
            guard += 1;
            if guard > 64 {
                return false;
            }
            cur = d.parent.and_then(|p| self.get(p));
        }
        false
    }
    /// Every spelling, sorted (for "did you mean").
    pub fn spellings(&self) -> Vec<&'static str> {
        self.by_alias.keys().copied().collect()
    }
    /// The definitions in table order.
    pub fn defs(&self) -> &[TypeDef] {
        &self.defs
    }
}

/// The physical type table (built once; the built-in table is checked by a unit test).
pub fn physical() -> &'static TypeTable {
    static T: OnceLock<TypeTable> = OnceLock::new();
    T.get_or_init(|| {
        TypeTable::build(PHYSICAL_TYPES).unwrap_or_else(|_| TypeTable { by_alias: BTreeMap::new(), defs: Vec::new() })
    })
}

/// The logical type table.
pub fn logical() -> &'static TypeTable {
    static T: OnceLock<TypeTable> = OnceLock::new();
    T.get_or_init(|| {
        TypeTable::build(LOGICAL_TYPES).unwrap_or_else(|_| TypeTable { by_alias: BTreeMap::new(), defs: Vec::new() })
    })
}

/// Canonical physical type name of a spelling.
pub fn physical_name(alias: &str) -> Option<&'static str> {
    physical().get(alias).map(|d| d.name)
}

/// Whether a canonical physical type is a file type (a descendant of `InFile`).
pub fn is_file_type(canon: &str) -> bool {
    physical().is_subtype(canon, "InFile")
}

/// File extension used for generated names of a physical type.
pub fn extension(canon: &str) -> &'static str {
    physical().get(canon).and_then(|d| d.ext).unwrap_or("dat")
}

/// The most specific physical file type a file extension denotes (`x.vtu` → `VTU`).
pub fn type_of_extension(path: &str) -> Option<&'static str> {
    let ext = Path::new(path).extension()?.to_str()?.to_ascii_lowercase();
    PHYSICAL_TYPES
        .iter()
        .find(|d| d.ext == Some(ext.as_str()) && d.name != "InFile" && d.name != "ContainerFile")
        .map(|d| d.name)
}

/// Physical compatibility: `a ≤ b` (canonical names; the numeric widenings `int ≤ float`, `uint ≤ int`, `ListI ≤
/// ListF` are value conversions, see [`convert_value`]).
pub fn physical_le(a: &str, b: &str) -> bool {
    physical().is_subtype(a, b)
}

/// Logical compatibility: `a ≤ b`; unknown (`None`) on either side is compatible.
pub fn logical_le(a: Option<&str>, b: Option<&str>) -> bool {
    match (a.and_then(|x| logical().get(x)), b.and_then(|x| logical().get(x))) {
        (Some(a), Some(b)) => logical().is_subtype(a.name, b.name),
        _ => true,
    }
}

/// Parse a boolean strictly: `1/true/yes/on` and `0/false/no/off` (any case).
pub fn parse_bool(s: &str) -> Option<bool> {
    match s.trim().to_ascii_lowercase().as_str() {
        "1" | "true" | "yes" | "on" => Some(true),
        "0" | "false" | "no" | "off" => Some(false),
        _ => None,
    }
}

/// Split a written list on any whitespace and commas.
pub fn split_list(s: &str) -> impl Iterator<Item = &str> {
    s.split(|c: char| c.is_whitespace() || c == ',').filter(|x| !x.is_empty())
}

fn parse_f64(s: &str) -> Option<f64> {
    let v: f64 = s.trim().parse().ok()?;
    v.is_finite().then_some(v)
}

/// Convert a written string to a value of canonical physical type `canon`. File types become absolute paths,
/// relative ones resolved against `base_dir`. The error names the value and the type.
pub fn convert_str(s: &str, canon: &str, base_dir: &Path) -> Result<Value, String> {
    let bad = || format!("`{s}` is not a valid `{canon}`");
    match canon {
        "float" => parse_f64(s).map(Value::Float).ok_or_else(bad),
        "int" => s.trim().parse::<i64>().map(Value::Int).map_err(|_| match parse_f64(s) {
            Some(_) => format!("`{s}` is not a valid `int` (a fractional or float-formatted value is never truncated)"),
            None => bad(),
        }),
        "uint" => s.trim().parse::<u64>().map(Value::UInt).map_err(|_| bad()),
        "bool" => parse_bool(s)
            .map(Value::Bool)
            .ok_or_else(|| format!("`{s}` is not a valid `bool` (use 1/0, true/false, yes/no, on/off)")),
        "str" => Ok(Value::Str(s.to_string())),
        "ListF" => split_list(s)
            .map(|x| parse_f64(x).ok_or_else(|| format!("`{x}` in `{s}` is not a valid float of `ListF`")))
            .collect::<Result<Vec<_>, _>>()
            .map(Value::ListF),
        "ListI" | "ListUI" => split_list(s)
            .map(|x| {
                let v = x.parse::<i64>().map_err(|_| format!("`{x}` in `{s}` is not a valid integer of `{canon}`"))?;
                if canon == "ListUI" && v < 0 {
                    return Err(format!("`{x}` in `{s}` is negative, `ListUI` holds unsigned integers"));
                }
                Ok(v)
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Value::ListI),
        _ if is_file_type(canon) || canon == "GenericMesh" => {
            let t = s.trim();
            if t.is_empty() {
                return Err(format!("empty path is not a valid `{canon}`"));
            }
            let p = PathBuf::from(t);
            Ok(Value::File(if p.is_absolute() { p } else { base_dir.join(p) }))
        }
        _ => Err(format!("unknown physical type `{canon}`")),
    }
}

/// Convert an already typed value to physical type `canon`: widenings (`int → float`, `ListI → ListF`), integral
/// floats to integers (never truncating), strings parsed, numbers rendered to `str`, file subtypes kept.
pub fn convert_value(v: &Value, canon: &str, base_dir: &Path) -> Result<Value, String> {
    let fail = || format!("a value {} cannot be converted to `{canon}`", describe(v));
    let int_of = |x: f64| -> Result<i64, String> {
        if x.fract() == 0.0 && x.abs() < 9.0e15 {
            Ok(x as i64)
        } else {
            Err(format!("`{x}` has a fractional part; converting it to `{canon}` would truncate it"))
        }
    };
    match (v, canon) {
        (Value::Str(s), _) => convert_str(s, canon, base_dir),
        (Value::Float(x), "float") => Ok(Value::Float(*x)),
        (Value::Int(x), "float") => Ok(Value::Float(*x as f64)),
        (Value::UInt(x), "float") => Ok(Value::Float(*x as f64)),
        (Value::Int(x), "int") => Ok(Value::Int(*x)),
        (Value::UInt(x), "int") => i64::try_from(*x).map(Value::Int).map_err(|_| fail()),
        (Value::Float(x), "int") => int_of(*x).map(Value::Int),
        (Value::UInt(x), "uint") => Ok(Value::UInt(*x)),
        (Value::Int(x), "uint") => u64::try_from(*x).map(Value::UInt).map_err(|_| fail()),
        (Value::Bool(b), "bool") => Ok(Value::Bool(*b)),
        (Value::Int(x), "bool") if *x == 0 || *x == 1 => Ok(Value::Bool(*x == 1)),
        (Value::Bool(b), "str") => Ok(Value::Str(b.to_string())),
        (Value::Int(x), "str") => Ok(Value::Str(x.to_string())),
        (Value::UInt(x), "str") => Ok(Value::Str(x.to_string())),
        (Value::Float(x), "str") => Ok(Value::Str(x.to_string())),
        (Value::File(p), "str") => Ok(Value::Str(p.display().to_string())),
        (Value::ListF(l), "ListF") => Ok(Value::ListF(l.clone())),
        (Value::ListI(l), "ListF") => Ok(Value::ListF(l.iter().map(|&x| x as f64).collect())),
        (Value::Float(x), "ListF") => Ok(Value::ListF(vec![*x])),
        (Value::Int(x), "ListF") => Ok(Value::ListF(vec![*x as f64])),
        (Value::ListI(l), "ListI") => Ok(Value::ListI(l.clone())),
        (Value::ListI(l), "ListUI") if l.iter().all(|&x| x >= 0) => Ok(Value::ListI(l.clone())),
        (Value::Int(x), "ListI") => Ok(Value::ListI(vec![*x])),
        (Value::ListF(l), "ListI" | "ListUI") => {
            l.iter().map(|&x| int_of(x)).collect::<Result<Vec<_>, _>>().map(Value::ListI)
        }
        (Value::File(p), c) if is_file_type(c) || c == "GenericMesh" => Ok(Value::File(p.clone())),
        _ => Err(fail()),
    }
}

/// Short description of a value for messages.
pub fn describe(v: &Value) -> String {
    match v {
        Value::Bool(b) => format!("`{b}` (bool)"),
        Value::Int(x) => format!("`{x}` (int)"),
        Value::UInt(x) => format!("`{x}` (uint)"),
        Value::Float(x) => format!("`{x}` (float)"),
        Value::Str(s) => format!("`{s}` (str)"),
        Value::ListF(l) => format!("of {} floats (ListF)", l.len()),
        Value::ListI(l) => format!("of {} integers (ListI)", l.len()),
        Value::File(p) => format!("`{}` (file)", p.display()),
        Value::Series(s) => format!("of {} files (series)", s.len()),
    }
}

/// Link-time registration of a converter between two physical types; the operator is an ordinary registered
/// operator whose first input takes the `from` file and whose first file output is of type `to`.
/// The check inserts it as an explicit task ([`crate::plan::TaskKind::Converter`]) on an edge whose physical types
/// do not match.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConverterRegistration {
    /// Source physical type (any spelling).
    pub from: &'static str,
    /// Target physical type (any spelling).
    pub to: &'static str,
    /// Alphabet name of the operator that converts.
    pub operator: &'static str,
}

inventory::collect!(ConverterRegistration);

/// Register a converter: `msml_core::register_converter!("VTK", "VTU", "ConvertVTKToVTU");`
#[macro_export]
macro_rules! register_converter {
    ($from:expr, $to:expr, $op:expr) => {
        $crate::inventory::submit! {
            $crate::types::ConverterRegistration { from: $from, to: $to, operator: $op }
        }
    };
}

/// Every registered converter, sorted (deterministic choice).
pub fn registered_converters() -> Vec<ConverterRegistration> {
    let mut v: Vec<ConverterRegistration> = inventory::iter::<ConverterRegistration>.into_iter().copied().collect();
    v.sort_by_key(|c| (c.from, c.to, c.operator));
    v.dedup();
    v
}

/// The shortest chain of converters (at most three) turning physical type `from` into something `≤ to`, or `None`.
/// A converter from `X` applies to any source `≤ X`.
pub fn find_conversion(
    from: &str,
    to: &str,
    converters: &[ConverterRegistration],
) -> Option<Vec<ConverterRegistration>> {
    let mut frontier: Vec<(String, Vec<ConverterRegistration>)> = vec![(from.to_string(), Vec::new())];
    for _ in 0..3 {
        let mut next = Vec::new();
        for (ty, chain) in &frontier {
            for c in converters {
                let (Some(cf), Some(ct)) = (physical_name(c.from), physical_name(c.to)) else { continue };
                if physical_le(ty, cf) && !chain.iter().any(|x| x == c) {
                    let mut ch = chain.clone();
                    ch.push(*c);
                    if physical_le(ct, to) {
                        return Some(ch);
                    }
                    next.push((ct.to_string(), ch));
                }
            }
        }
        frontier = next;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_tables_build() {
        TypeTable::build(PHYSICAL_TYPES).unwrap();
        TypeTable::build(LOGICAL_TYPES).unwrap();
        assert_eq!(physical_name("file.vtk"), Some("VTK"));
        assert_eq!(physical_name("vector.int"), Some("ListI"));
        assert_eq!(physical_name("string"), Some("str"));
    }

    #[test]
    fn alias_collision_is_refused() {
        let defs =
            [t("ListI", None, &["ListI", "vector.int"], None), t("ListS", None, &["vector.string", "ListI"], None)];
        let e = TypeTable::build(&defs).unwrap_err();
        assert!(e.contains("`ListI`") && e.contains("ListS"), "{e}");
    }

    #[test]
    fn hierarchy() {
        assert!(physical_le("VTU", "VTK"));
        assert!(physical_le("VTP", "InFile"));
        // A JSON output feeds a generic `file` input and is named `.json`.
        assert!(physical_le("JSON", "InFile") && !physical_le("InFile", "JSON"));
        assert_eq!(extension("JSON"), "json");
        assert!(!physical_le("VTK", "VTU"));
        assert!(!physical_le("float", "int"));
        assert!(logical_le(Some("TetrahedralVolume"), Some("Mesh")));
        assert!(!logical_le(Some("VectorImage3D"), Some("VolumeMesh")));
        assert!(logical_le(Some("Geometry"), Some("Mesh")));
        assert!(logical_le(None, Some("Mesh")));
        assert!(logical_le(Some("Mesh"), Some("object")));
    }

    #[test]
    fn strict_conversions() {
        let b = Path::new("/base");
        for s in ["1", "true", "YES", "on"] {
            assert_eq!(convert_str(s, "bool", b).unwrap(), Value::Bool(true));
        }
        for s in ["0", "false", "No", "off"] {
            assert_eq!(convert_str(s, "bool", b).unwrap(), Value::Bool(false));
        }
        let e = convert_str("maybe", "bool", b).unwrap_err();
        assert!(e.contains("maybe") && e.contains("bool"));
        assert!(convert_str("3.0", "int", b).is_err());
        assert!(convert_str("abc", "float", b).unwrap_err().contains("abc"));
        assert_eq!(convert_str("2350.7", "float", b).unwrap(), Value::Float(2350.7));
        assert_eq!(convert_str("1, 2\t3\n4", "ListI", b).unwrap(), Value::ListI(vec![1, 2, 3, 4]));
        assert!(convert_str("1 2.3", "ListI", b).is_err());
        assert_eq!(convert_str("0.5,1e3", "ListF", b).unwrap(), Value::ListF(vec![0.5, 1000.0]));
        assert_eq!(convert_str("a/x.vtp", "VTP", b).unwrap(), Value::File("/base/a/x.vtp".into()));
        assert!(convert_str("inf", "float", b).is_err());
        assert!(convert_str("-1", "ListUI", b).is_err());
    }

    #[test]
    fn value_conversions_never_truncate() {
        let b = Path::new("/");
        assert_eq!(convert_value(&Value::Float(3.0), "int", b).unwrap(), Value::Int(3));
        assert!(convert_value(&Value::Float(2350.7), "int", b).is_err());
        assert_eq!(convert_value(&Value::ListI(vec![1, 2]), "ListF", b).unwrap(), Value::ListF(vec![1.0, 2.0]));
        assert!(convert_value(&Value::ListF(vec![1.5]), "ListI", b).is_err());
        assert_eq!(convert_value(&Value::Int(7), "float", b).unwrap(), Value::Float(7.0));
        assert!(convert_value(&Value::ListF(vec![1.0]), "VTK", b).is_err());
    }

    #[test]
    fn conversion_search() {
        let c = [ConverterRegistration { from: "VTK", to: "VTU", operator: "ConvertVTKToVTU" }];
        let ch = find_conversion("VTK", "VTU", &c).unwrap();
        assert_eq!(ch.len(), 1);
        assert!(find_conversion("VTP", "VTU", &c).is_some(), "a VTP is a VTK, so the converter applies");
        assert!(find_conversion("INP", "VTU", &c).is_none());
        assert_eq!(type_of_extension("mesh.VTU"), Some("VTU"));
        assert_eq!(type_of_extension("m.inp"), Some("INP"));
    }
}
