//! The shipped parameter files load in the node (`--params-file`) and offline, and
//! params/default.yaml is exactly the embedded defaults, naming every parameter of the table.

use half_car::config::{table, PlantSettings, PARAMS};
use half_car::ros::{args, node};

fn load(file: &str) -> PlantSettings {
    let a = args::parse(&["--ros-args".into(), "--params-file".into(), file.into()], "half_car", node::declares).unwrap();
    node::settings_from_args(&a).unwrap_or_else(|e| panic!("{file}: {e}"))
}

#[test]
fn default_yaml_is_the_embedded_defaults_and_complete() {
    let text = std::fs::read_to_string("params/default.yaml").unwrap();
    // Every name kept (`|_| true`): an unknown one in its /** section must count, not be ignored.
    let p = half_car::config::yaml::parse_params_file(&text, "/half_car", |_| true).unwrap().params;
    for def in PARAMS {
        assert!(p.iter().any(|(n, _)| n == def.name), "params/default.yaml lacks {}", def.name);
    }
    assert_eq!(p.len(), PARAMS.len(), "unknown names in params/default.yaml");
    assert_eq!(load("params/default.yaml"), PlantSettings::default());
}

#[test]
fn variant_files_select_their_absorber() {
    for (file, kind) in [("params/original.yaml", "original"), ("params/ines.yaml", "ines"), ("params/ides.yaml", "ides")] {
        let s = load(file);
        assert_eq!(s.params.kind.name(), kind, "{file}");
        let d = s.params.kind.default_params();
        assert_eq!((s.params.front.kb, s.params.rear.cb), (d.kb, d.cb), "{file}");
        // Also valid under the node's namespace and another node name (section '/**').
        let a = args::parse(&["--ros-args".into(), "-r".into(), "__ns:=/car2".into(), "--params-file".into(), file.into()], "half_car", node::declares).unwrap();
        assert_eq!(node::settings_from_args(&a).unwrap(), s);
        assert!(table::apply(&PlantSettings::default(), &[], table::Typing::Strict, true).is_ok());
    }
}
