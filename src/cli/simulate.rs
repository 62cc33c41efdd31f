//! `simulate`: simulated recordings, experiments and the sample data.

use super::*;

pub(super) fn simulate(args: crate::sim::SimulateArgs) -> Result<()> {
    let config = args.config();
    if let Some(dir) = &args.sample_data {
        for report in crate::sim::sample_data(dir)? {
            print!("{report}");
        }
    } else if let Some(dir) = &args.experiment {
        for trial in crate::sim::experiment(&config, dir, args.trials)? {
            print!("{}", trial.report);
        }
        println!("wrote {}", dir.join("experiment.csv").display());
    } else if let Some(out) = &args.out {
        let report = crate::sim::simulate(&config, out)?;
        print!("{report}");
        // The ground truth beside the recording, for `evaluate` and `fit`.
        println!("wrote {}", crate::sim::write_fault_windows(&report)?.display());
    }
    Ok(())
}
