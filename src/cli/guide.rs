//! `guide [TOPIC]`: the long explanations (what each setting does and why, the capture's files,
//! the method and the engine as built), printed from the texts beside this file; `--help` has the
//! flags, the README the overview.

/// Each topic's name, what it covers, and its text.
const TOPICS: &[(&str, &str, &str)] = &[
    ("setup", "what the two commands install, lavapipe and Mesa", include_str!("guide/setup.md")),
    ("commands", "every subcommand and its flags, at length", include_str!("guide/commands.md")),
    ("batch", "many takes: the manifest, workers, shards, Slurm", include_str!("guide/batch.md")),
    ("library", "using the crate from Rust", include_str!("guide/library.md")),
    ("capture", "a capture on disk: calibration, masks, images, videos, keypoints", include_str!("guide/capture.md")),
    ("method", "the method as built: body, PSO, fitness, the search", include_str!("guide/method.md")),
    ("engine", "the Vulkan engine: stages, buffers, barriers", include_str!("guide/engine.md")),
    ("numbers", "accuracy and speed, in words", include_str!("guide/numbers.md")),
];

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The topic (none: the list)
    pub topic: Option<String>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let Some(topic) = a.topic else {
        for (name, what, _) in TOPICS {
            println!("{name:10} {what}");
        }
        return Ok(());
    };
    match TOPICS.iter().find(|(name, _, _)| *name == topic) {
        Some((_, _, text)) => print!("{text}"),
        None => {
            let names: Vec<&str> = TOPICS.iter().map(|t| t.0).collect();
            anyhow::bail!("no guide topic `{topic}` (choose {})", vk_posetrack::choices::list(&names))
        }
    }
    Ok(())
}
