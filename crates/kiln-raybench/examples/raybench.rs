//! `cargo run --release -p kiln-raybench --example raybench -- [--scene S,...] [--rays N] [--json F]`

fn main() -> anyhow::Result<()> {
    kiln_raybench::main()
}
