//! The BC data XML (`bcdata.xml`, HiFlow3 formats doc §2): fixed, displaced and Neumann point blocks, numbers in
//! fixed notation (`%.15f`), `,` between components and `;` between points, no trailing `;`.

use msml_geom::{P3, V3};

fn triplets<'a>(it: impl Iterator<Item = [f64; 3]> + 'a) -> String {
    it.map(|v| format!("{:.15},{:.15},{:.15}", v[0], v[1], v[2])).collect::<Vec<_>>().join(";")
}

/// Render a BC data file. Every block is written (count 0 and empty text for absent ones), as the evolved
/// exporter does.
pub fn bc_data_xml(displaced: (&[P3], &[V3]), neumann: (&[P3], &[V3])) -> String {
    let (dp, dd) = displaced;
    let (np, nf) = neumann;
    let mut s = String::new();
    s.push_str("<Param>\n  <BCData>\n");
    s.push_str("    <FixedConstraintsBCs>\n      <NumberOfFixedDirichletPoints>0</NumberOfFixedDirichletPoints>\n      <fDPoints></fDPoints>\n      <fDisplacements></fDisplacements>\n    </FixedConstraintsBCs>\n");
    s.push_str(&format!(
        "    <DisplacementConstraintsBCs>\n      <NumberOfDisplacedDirichletPoints>{}</NumberOfDisplacedDirichletPoints>\n      <dDPoints>{}</dDPoints>\n      <dDisplacements>{}</dDisplacements>\n    </DisplacementConstraintsBCs>\n",
        dp.len(),
        triplets(dp.iter().map(|p| [p.x, p.y, p.z])),
        triplets(dd.iter().map(|p| [p.x, p.y, p.z]))
    ));
    s.push_str(&format!(
        "    <NeumannForceBCs>\n      <NumberOfNeumannForceBCs>{}</NumberOfNeumannForceBCs>\n      <nBCPoints>{}</nBCPoints>\n      <nBCForce_ScaleAndDirection>{}</nBCForce_ScaleAndDirection>\n    </NeumannForceBCs>\n",
        np.len(),
        triplets(np.iter().map(|p| [p.x, p.y, p.z])),
        triplets(nf.iter().map(|p| [p.x, p.y, p.z]))
    ));
    s.push_str("  </BCData>\n</Param>\n");
    s
}

/// Read the triplets of block `<tag>…</tag>` from a BC data text (tolerant: whitespace anywhere, optional
/// trailing `;`). Returns `None` if the tag is absent or a number does not parse.
pub fn read_triplets(xml: &str, tag: &str) -> Option<Vec<[f64; 3]>> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let start = xml.find(&open)? + open.len();
    let end = start + xml[start..].find(&close)?;
    let body: String = xml[start..end].chars().filter(|c| !c.is_whitespace()).collect();
    let mut out = Vec::new();
    for t in body.split(';').filter(|t| !t.is_empty()) {
        let v: Vec<f64> = t.split(',').map(|x| x.parse::<f64>()).collect::<Result<_, _>>().ok()?;
        if v.len() != 3 {
            return None;
        }
        out.push([v[0], v[1], v[2]]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let p = [P3::new(1.5, -2.0, 3.25), P3::new(0.0, 1e-7, 123456.5)];
        let d = [V3::new(0.1, 0.2, 0.3), V3::new(-1.0, 0.0, 2.0)];
        let s = bc_data_xml((&p, &d), (&[], &[]));
        assert!(s.contains("<NumberOfDisplacedDirichletPoints>2<"));
        assert!(
            s.contains("1.500000000000000,-2.000000000000000,3.250000000000000;0.000000000000000,0.000000100000000")
        );
        for tag in ["dDPoints", "dDisplacements"] {
            let body = &s[s.find(&format!("<{tag}>")).unwrap() + tag.len() + 2..s.find(&format!("</{tag}>")).unwrap()];
            assert!(!body.contains('e') && !body.contains('E'), "fixed notation only: {body}");
        }
        let back = read_triplets(&s, "dDPoints").unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[1][2], 123456.5);
        assert_eq!(read_triplets(&s, "nBCPoints").unwrap().len(), 0);
    }
}
