//! Two or three examples per command, shown at the end of its long help
//! (`fullcar CMD --help`). Each is a command line a test parses with the
//! same clap definitions, so an example never names a flag that is gone.

/// The examples of command `name`: (what it does, the command line).
pub fn of(name: &str) -> &'static [(&'static str, &'static str)] {
    match name {
        "simulate" => &[
            ("34 periods at the paper's chaotic 3.4 Hz after 300, every 10th step written, with a figure", "fullcar simulate --frequency 3.4 --transient 300 --periods 34 --every 10 --out run.csv --plot run.png"),
            ("the same with the adaptive Dormand-Prince reference", "fullcar simulate --frequency 3.4 --transient 300 --periods 34 --method adaptive --out ref.csv"),
            ("20 s on a class D road at 25 m/s, with the road heights, accelerations, forces and tire loads", "fullcar simulate --road iso8608 --class D --speed 25 --duration 20 --every 10 --derived --out rough.csv --plot rough.png"),
        ],
        "ride" => &[
            ("comfort on a class C road at 5-40 m/s over 64 realizations, for 16 damping scales", "fullcar ride --road iso8608 --class C --speed 5:40:36 --realizations 64 --vary d_n=0.5:2:16 --out ride.csv --plot ride.png"),
            ("a 10 cm speed bump at 8 m/s", "fullcar ride --road bump --bump-height 0.1 --bump-length 0.4 --speed 8 --out bump.csv"),
            ("a measured profile", "fullcar ride --road profile --profile road.csv --speed 15 --out measured.csv"),
        ],
        "params" => &[
            ("the defaults", "fullcar params"),
            ("with a config file and an override (the later --set wins)", "fullcar params --config car.toml --set D_N=0.8"),
        ],
        "info" => &[("the GPU adapters found", "fullcar info")],
        "validate" => &[
            ("the GPU in f32 against the f64 CPU", "fullcar validate"),
            ("in f64", "fullcar validate --precision f64"),
        ],
        "sweep" => &[
            ("up and down over 2-6 Hz, each frequency settled", "fullcar sweep --from 2 --to 6 --step 0.005 --out sweep.csv --plot sweep.png"),
            ("64 sweeps at once over the damping scale (heat maps)", "fullcar sweep --from 2 --to 6 --step 0.01 --vary d_n=0.5:2:64 --out dn.csv --plot dn.png"),
            ("only upward, on the GPU", "fullcar sweep --from 3 --to 5 --step 0.001 --direction up --backend gpu --out up.csv"),
        ],
        "poincare" => &[
            ("the paper's Fig. 3", "fullcar poincare --frequency 3.4 --transient 300 --points 1000 --out p.csv --plot p.png"),
        ],
        "bifurcation" => &[
            ("the paper's Fig. 4 over D_N", "fullcar bifurcation --param d_n --from 0.3 --to 2 --count 1000 --points 200 --out bif.csv --plot bif.png"),
            ("over frequency, each value starting where the last ended", "fullcar bifurcation --param frequency --from 3 --to 4 --count 200 --continuation up --out f.csv"),
        ],
        "reproduce" => &[
            ("the paper's figures and the summary in fullcar-out/", "fullcar reproduce"),
            ("a quick look at a 0.01 Hz step", "fullcar reproduce --step 0.01 --out quick"),
        ],
        "lyapunov" => &[
            ("is 3.4 Hz chaotic?", "fullcar lyapunov --frequency 3.4"),
            ("all 14 exponents with their convergence", "fullcar lyapunov --frequency 3.4 --spectrum --trace spectrum.csv"),
        ],
        "orbit" => &[
            ("the period-1 orbit inside the period-2 band (unstable: a period doubling)", "fullcar orbit --frequency 4.6 --transient 300 --out orbit.json"),
            ("the period-2 orbit there", "fullcar orbit --frequency 4.6 --period 2 --transient 300 --out orbit2.json"),
        ],
        "continue" => &[
            ("the branch the up sweep follows, through its fold at 3.8386 Hz", "fullcar continue --from 3.0 --to 4.2 --out branch.csv --plot branch.png"),
            ("with the period-2 branch of each doubling", "fullcar continue --from 4.2 --to 4.7 --follow-doublings 1 --out pd.csv"),
            ("32 values of D_N at once: the two-parameter diagram", "fullcar continue --from 3.0 --to 4.2 --vary d_n=0.5:2:32 --out vary.csv --plot vary.png"),
        ],
        "completions" => &[("bash completions", "fullcar completions bash")],
        "man" => &[
            ("the manual page", "fullcar man"),
            ("the page of one command (pipe it to `man -l -` to read it)", "fullcar man sweep"),
        ],
        "chaos-map" => &[
            ("where the car is chaotic over frequency and D_N (a GPU job)", "fullcar chaos-map --x frequency:0.5:15:512 --y d_n:0.3:2:256 --backend gpu --out chaos.csv --plot chaos.png"),
        ],
        "basin" => &[
            ("which initial states reach which attractor at 3.2 Hz", "fullcar basin --frequency 3.2 --x z_s:-0.5:0.5:60 --y z_s_dot:-5:5:60 --out basin.csv --plot basin.png"),
        ],
        "bench" => &[
            ("one CPU thread, all threads and the GPU on 2,000-65,536 members", "fullcar bench --members 2000,16000,65536 --periods 4 --json bench.json"),
        ],
        "merge" => &[
            ("a sweep run as 4 shards, joined", "fullcar merge --out dn.csv dn.1.csv dn.2.csv dn.3.csv dn.4.csv"),
        ],
        "sensitivity" => &[
            ("which parameter removes the chaos at 3.4 Hz", "fullcar sensitivity --out sens.csv --plot sens.png"),
            ("only the dampers", "fullcar sensitivity --params c_suf,c_sdf,c_sur,c_sdr --out dampers.csv"),
        ],
        "verify" => &[("a run's files against its record", "fullcar verify sweep.run.json")],
        _ => &[],
    }
}

/// The examples of `name` as the text after its long help.
pub fn text(name: &str) -> String {
    let mut s = String::from("Examples:\n");
    for (what, line) in of(name) {
        s.push_str(&format!("  # {what}\n  {line}\n"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::commands::Cli;
    use clap::{CommandFactory, Parser};

    #[test]
    fn every_command_has_examples_that_parse() {
        for sub in Cli::command().get_subcommands() {
            let name = sub.get_name();
            let examples = of(name);
            assert!(!examples.is_empty(), "`{name}` has no examples");
            for (_, line) in examples {
                let words: Vec<&str> = line.split_whitespace().collect();
                if let Err(e) = Cli::try_parse_from(&words) {
                    panic!("`{line}` does not parse: {e}");
                }
            }
            let help = sub.clone().render_long_help().to_string();
            assert!(
                help.contains("Examples:"),
                "`{name} --help` shows no examples"
            );
        }
    }
}
