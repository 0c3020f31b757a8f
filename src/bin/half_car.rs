fn main() -> std::process::ExitCode {
    half_car::cli::main()
}
