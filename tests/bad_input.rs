//! Malformed scenes: each is a located `SceneError` (file, line:col, element, what is wrong),
//! never a panic, a hang or an allocation sized by a number the file claims.

use icefall::scene::{SceneError, collada_read};

const BASE: &str = include_str!("fixtures/handwritten/blender_matrix.dae");

/// BASE with the first `old` replaced by `new` (which must be there: a typo here would make the
/// test pass for the wrong reason).
fn edited(old: &str, new: &str) -> String {
    assert!(BASE.contains(old), "fixture has no {old:?}");
    BASE.replacen(old, new, 1)
}

#[track_caller]
fn fails(text: &str, element: &str, message_part: &str) -> SceneError {
    let err = collada_read::parse_str(text, "bad.dae").expect_err("should not load");
    assert_eq!(err.element, element, "{err}");
    assert!(err.message.contains(message_part), "{err}");
    assert_eq!(err.file, "bad.dae");
    let (line, col) = err.pos.expect("located");
    assert!(line >= 1 && col >= 1);
    assert!(!err.to_string().contains('\n'));
    err
}

/// 1-based line of the first occurrence of `marker` in `text`.
fn line_of(text: &str, marker: &str) -> u32 {
    text[..text.find(marker).unwrap()].matches('\n').count() as u32 + 1
}

#[test]
fn the_base_fixture_loads() {
    collada_read::parse_str(BASE, "ok.dae").unwrap();
}

#[test]
fn broken_xml_is_located_where_it_breaks() {
    assert_eq!(fails("", "XML", "").pos, Some((1, 1)));
    let text = edited("</library_lights>", "</library_light>");
    let err = fails(&text, "XML", "expected 'library_lights' tag");
    assert_eq!(err.pos.unwrap().0, line_of(&text, "</library_light>"));
    // Truncated: located at the end of what is there.
    let cut = &BASE[..BASE.len() / 2];
    let err = fails(cut, "XML", "");
    assert_eq!(err.pos.unwrap().0, cut.matches('\n').count() as u32 + 1);
    fails(
        "<?xml version=\"1.0\"?><!DOCTYPE x [<!ENTITY a \"aaaa\">]><COLLADA/>",
        "XML",
        "DTD",
    );
}

#[test]
fn binary_and_wrong_root() {
    let err = collada_read::parse_bytes(b"<COLLADA>\n\x89PNG\r\n\x1a\n\xff\xfe", "bin.dae").unwrap_err();
    assert_eq!((err.element.as_str(), err.pos), ("file", Some((2, 1))));
    assert!(err.message.contains("UTF-8"));
    fails(
        "<?xml version=\"1.0\"?>\n<svg><g/></svg>",
        "<svg>",
        "not a COLLADA document",
    );
}

#[test]
fn dangling_and_mistyped_references() {
    let text = edited(r##"url="#ice_000-mesh""##, r##"url="#nothing""##);
    let err = fails(&text, "<instance_geometry>", "no element has id \"nothing\"");
    assert_eq!(err.pos.unwrap().0, line_of(&text, "#nothing"));
    fails(
        &edited(r##"url="#Area-light""##, r##"url="#Camera-camera""##),
        "<instance_light>",
        "refers to a <camera>",
    );
    fails(
        &edited(
            r##"source="#ice_000-mesh-positions-array""##,
            r##"source="#gone""##,
        ),
        "<accessor>",
        "no element has id",
    );
    fails(
        &edited(r##"target="#ice-material""##, r##"target="#x""##),
        "<instance_material>",
        "no element",
    );
    fails(
        &edited(r##"url="#ice-effect""##, r##"url="ice-effect""##),
        "<instance_effect>",
        "not a reference",
    );
    fails(
        &edited(
            r##"<instance_visual_scene url="#Scene"/>"##,
            r##"<instance_visual_scene/>"##,
        ),
        "<instance_visual_scene>",
        "missing attribute url",
    );
}

#[test]
fn indices_out_of_range_and_counts_that_disagree() {
    fails(
        &edited("<p>0 0 3 0 2 0", "<p>8 0 3 0 2 0"),
        "<p>",
        "index 8 at offset 0 is out of range (its source has 8)",
    );
    fails(
        &edited("<p>0 0 3 0 2 0", "<p>0 6 3 0 2 0"),
        "<p>",
        "index 6 at offset 1",
    );
    fails(
        &edited("<p>0 0 3 0 2 0", "<p>0 0 3 0 2"),
        "<p>",
        "not whole triangles",
    );
    fails(
        &edited(
            r#"<triangles material="ice-material" count="12">"#,
            r#"<triangles material="ice-material" count="13">"#,
        ),
        "<triangles>",
        "holds 12 triangles",
    );
    fails(
        &edited(r#"count="24">-0.5"#, r#"count="23">-0.5"#),
        "<float_array>",
        "holds 24 numbers",
    );
    fails(
        &edited(
            r##"-positions-array" count="8""##,
            r##"-positions-array" count="9""##,
        ),
        "<accessor>",
        "needs more than the 24 numbers",
    );
    fails(
        &edited("<p>0 0 3 0 2 0", "<p>0 0 -3 0 2 0"),
        "<p>",
        "\"-3\" is not an index",
    );
    fails(
        &edited("<p>0 0 3 0 2 0", "<p>0 0 4294967296 0 2 0"),
        "<p>",
        "is not an index",
    );
}

#[test]
fn counts_claiming_a_billion_elements_are_refused_without_allocating() {
    let billion = "1000000000";
    fails(
        &edited(r#"count="24">-0.5"#, &format!(r#"count="{billion}">-0.5"#)),
        "<float_array>",
        "holds 24 numbers",
    );
    fails(
        &edited(
            r##"-positions-array" count="8""##,
            &format!(r##"-positions-array" count="{billion}""##),
        ),
        "<accessor>",
        "needs more",
    );
    fails(
        &edited(r#"count="12">"#, &format!(r#"count="{billion}">"#)),
        "<triangles>",
        "holds 12 triangles",
    );
    fails(
        &edited(r#"stride="3">"#, r#"stride="18446744073709551615">"#),
        "<accessor>",
        "needs more",
    );
    fails(
        &edited(r#"count="12">"#, r#"count="99999999999999999999">"#),
        "<triangles>",
        "not a non-negative integer",
    );
}

#[test]
fn nan_inf_and_non_numbers() {
    fails(
        &edited("-0.5 -0.5 -0.5 0.5", "NaN -0.5 -0.5 0.5"),
        "<float_array>",
        "\"NaN\" is not a finite number",
    );
    fails(
        &edited("-0.5 -0.5 -0.5 0.5", "-inf -0.5 -0.5 0.5"),
        "<float_array>",
        "not a finite number",
    );
    fails(
        &edited("-0.5 -0.5 -0.5 0.5", "1e999 -0.5 -0.5 0.5"),
        "<float_array>",
        "not a finite number",
    );
    fails(
        &edited("-0.5 -0.5 -0.5 0.5", "-0,5 -0.5 -0.5 0.5"),
        "<float_array>",
        "\"-0,5\" is not a number",
    );
    fails(
        &edited("0 -1 0 0.2 2 0 0 0.1", "0 -1 0 0.2 2 0 0 inf"),
        "<matrix>",
        "not a finite number",
    );
    fails(
        &edited("0 -1 0 0.2 2 0 0 0.1 0 0 1 1.4 0 0 0 1", "0 -1 0 0.2"),
        "<matrix>",
        "expected 16 numbers, found 4",
    );
    fails(
        &edited("<xfov sid=\"xfov\">54.43223", "<xfov sid=\"xfov\">180"),
        "<xfov>",
        "between 0° and 180°",
    );
    fails(
        &edited(
            "<energy sid=\"blender_energy\" type=\"float\">200",
            "<energy sid=\"blender_energy\" type=\"float\">lots",
        ),
        "<energy>",
        "not a number",
    );
    // Numbers that are finite but overflow once multiplied: 1e300 · 1e300.
    let text = edited(
        "0 -1 0 0.2 2 0 0 0.1 0 0 1 1.4",
        "1e300 0 0 1e300 0 1e300 0 0 0 0 1e300 0",
    );
    let text = text.replacen(r#"<node id="ice_000" name="ice_000" type="NODE">"#, r#"<node id="outer"><matrix>1e300 0 0 0 0 1e300 0 0 0 0 1e300 0 0 0 0 1</matrix><node id="ice_000" name="ice_000" type="NODE">"#, 1);
    let text = text.replacen(
        "</node>\n      <node id=\"Floor\"",
        "</node></node>\n      <node id=\"Floor\"",
        1,
    );
    fails(&text, "<node>", "overflows");
}

#[test]
fn unsupported_or_impossible_structure() {
    fails(
        &edited("<up_axis>Z_UP</up_axis>", "<up_axis>W_UP</up_axis>"),
        "<up_axis>",
        "not X_UP, Y_UP or Z_UP",
    );
    fails(
        &edited(r#"meter="1""#, r#"meter="0""#),
        "<unit>",
        "not a positive number",
    );
    fails(
        &edited("<perspective>", "<orthographic>").replacen("</perspective>", "</orthographic>", 1),
        "<technique_common>",
        "only <perspective>",
    );
    fails(
        &edited(
            r#"<type sid="type" type="int">4</type>"#,
            r#"<type sid="type" type="int">7</type>"#,
        ),
        "<type>",
        "unknown Blender light type 7",
    );
    fails(
        &edited(
            r#"<matrix sid="transform">0 -1 0 0.2"#,
            r#"<skew>45 0 1 0 1 0 0</skew><matrix sid="transform">0 -1 0 0.2"#,
        ),
        "<skew>",
        "not supported",
    );
    let polylist = r##"<polylist material="ice-material" count="1">
          <input semantic="VERTEX" source="#ice_000-mesh-vertices" offset="0"/>
          <vcount>2</vcount><p>0 1</p></polylist>
        <triangles material="ice-material" count="12">"##;
    fails(
        &edited(r#"<triangles material="ice-material" count="12">"#, polylist),
        "<vcount>",
        "a polygon with 2 vertices",
    );
    let holes = r##"<polygons count="1"><input semantic="VERTEX" source="#ice_000-mesh-vertices" offset="0"/><ph><p>0 1 2 3</p><h>4 5 6</h></ph></polygons>
        <triangles material="ice-material" count="12">"##;
    fails(
        &edited(r#"<triangles material="ice-material" count="12">"#, holes),
        "<ph>",
        "holes are not supported",
    );
    fails(
        &edited("<vertices id=\"ice_000-mesh-vertices\">", "<vertices id=\"v\">"),
        "<input>",
        "no element has id",
    );
}

#[test]
fn a_scene_without_geometry_is_an_error() {
    let start = BASE.find(r#"<node id="ice_000""#).unwrap();
    let end = BASE.find(r#"<node id="Camera""#).unwrap();
    let text = format!("{}{}", &BASE[..start], &BASE[end..]);
    fails(&text, "<visual_scene>", "has no geometry");
    fails(
        &edited("<library_visual_scenes>", "<library_visual_scenez>")
            .replace("</library_visual_scenes>", "</library_visual_scenez>")
            .replace(
                "<scene>\n    <instance_visual_scene url=\"#Scene\"/>\n  </scene>",
                "",
            ),
        "<COLLADA>",
        "has no <visual_scene>",
    );
}

#[test]
fn deep_nesting_and_exponential_instance_node_are_bounded() {
    let open = "<node>".repeat(5000);
    let close = "</node>".repeat(5000);
    let text = edited(
        r#"<node id="Floor""#,
        &format!(r#"{open}{close}<node id="Floor""#),
    );
    fails(&text, "<node>", "nest deeper than");

    // n0 holds the cube; each n(k+1) instances n(k) twice: 2^30 cubes if expanded.
    let mut library =
        String::from(r##"<library_nodes><node id="n0"><instance_geometry url="#ice_000-mesh"/></node>"##);
    for k in 0..30 {
        library += &format!(
            r##"<node id="n{}"><instance_node url="#n{k}"/><instance_node url="#n{k}"/></node>"##,
            k + 1
        );
    }
    library += "</library_nodes><library_visual_scenes>";
    let text = edited("<library_visual_scenes>", &library).replacen(
        r#"<node id="Floor""#,
        r##"<node id="bomb"><instance_node url="#n30"/></node><node id="Floor""##,
        1,
    );
    let started = std::time::Instant::now();
    fails(&text, "<node>", "expands to more than");
    // Not a timing assertion on speed, a guard against an expansion that never stops.
    assert!(started.elapsed().as_secs() < 20);
}
