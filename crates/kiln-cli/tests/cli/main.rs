//! The CLI integration tests, one binary: each module was its own test binary, and linking
//! twenty copies of the whole stack cost more CI time than running them; in one harness the
//! tests of every module also share the cores instead of waiting for the slowest module.

mod atlas;
mod bad_input;
mod bake;
mod bench;
mod characters;
mod common;
mod cycles_diffuse;
mod cycles_scenes;
mod demo;
mod diffuse_light;
mod directional;
mod doc_blocks;
mod engines;
mod exposure;
mod features;
mod fuzz_replay;
mod gl_limits;
mod help;
mod hostile_corpus;
mod light_model;
mod morph;
mod oracle;
mod outputs;
mod prebaked;
mod probes;
mod real_files;
mod reflections;
mod reflections_page;
mod resource_limits;
mod shadows;
mod shards;
mod skinning_cli;
mod view;
mod watch;
mod web;
