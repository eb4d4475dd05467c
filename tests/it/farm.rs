//! Planned jobs: tasks rendered by separate processes merge into the single-process render bit
//! for bit; the task index comes from the schedulers' variables in order; reruns are
//! idempotent; and every fault (missing or foreign tiles, bad manifests, bad indices) is a
//! clear exit 2 that writes nothing.

use crate::common;

use exr::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whitted_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_whitted"));
    cmd.args(args).current_dir(common::repo());
    for v in whitted::job::TASK_INDEX_VARS {
        cmd.env_remove(v);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("run whitted")
}

fn whitted(args: &[&str]) -> Output {
    whitted_env(args, &[])
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// A path in this test run's scratch folder (fresh for each run: see `common::scratch`).
fn tmp(name: &str) -> PathBuf {
    common::scratch("farm").join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const SIZE: [&str; 4] = ["--width", "96", "--height", "64"];

/// Plans the showcase into `name` with extra arguments; returns the job folder and task count.
fn plan(name: &str, extra: &[&str]) -> (PathBuf, usize) {
    let job = tmp(name);
    let _ = std::fs::remove_dir_all(&job);
    let mut args = vec!["plan", "scenes/showcase.toml", "-o", s(&job)];
    args.extend(SIZE);
    args.extend(extra);
    let o = ok(whitted(&args));
    let tasks = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
    (job, tasks)
}

fn exr_bits(path: &Path) -> Vec<(String, Vec<u32>)> {
    common::exr_channel_bits(&read_all_flat_layers_from_file(path).unwrap().layer_data[0])
}

#[test]
fn tasks_in_separate_processes_merge_into_the_single_render() {
    let render = ["--samples", "4", "--aov", "depth,normal,albedo"];
    let (job, tasks) = plan(
        "merge-job",
        &[
            &["--tiles", "3x2", "--tiles-per-task", "2", "--image"][..],
            &[s(&tmp("merged.exr"))],
            &render[..],
        ]
        .concat(),
    );
    assert_eq!(tasks, 3);
    // Each task by a different scheduler's variable.
    let vars = ["WHITTED_TASK_INDEX", "SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"];
    for (k, var) in vars.iter().enumerate() {
        let i = k.to_string();
        let o = ok(whitted_env(&["render", "--job", s(&job)], &[(var, &i)]));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("task {k} done")), "{err}");
        assert!(
            !err.contains("Progress:"),
            "a render under a second logs its statistics alone: {err}"
        );
    }
    ok(whitted(&["status", s(&job)]));
    ok(whitted(&["merge", s(&job)]));
    let single = tmp("single.exr");
    ok(whitted(
        &[
            &["render", "scenes/showcase.toml", "-o", s(&single)][..],
            &SIZE[..],
            &render[..],
        ]
        .concat(),
    ));
    assert_eq!(
        exr_bits(&tmp("merged.exr")),
        exr_bits(&single),
        "merged EXR vs single render"
    );
    // A PNG merge too, with the plan's exposure applied once, after the merge.
    let png = tmp("merged.png");
    ok(whitted(&["merge", s(&job), "-o", s(&png)]));
    let single_png = tmp("single.png");
    ok(whitted(
        &[
            &["render", "scenes/showcase.toml", "-o", s(&single_png), "--samples", "4"][..],
            &SIZE[..],
        ]
        .concat(),
    ));
    assert_eq!(
        image::open(&png).unwrap().to_rgb8(),
        image::open(&single_png).unwrap().to_rgb8()
    );
}

#[test]
fn an_adaptive_job_merges_into_the_single_render_too() {
    let (job, tasks) = plan("adaptive-job", &["--tile-size", "40", "--adaptive", "0.05"]);
    for i in 0..tasks {
        ok(whitted(&["render", "--job", s(&job), "--task", &i.to_string(), "-q"]));
    }
    let merged = tmp("adaptive.png");
    ok(whitted(&["merge", s(&job), "-o", s(&merged)]));
    let single = tmp("adaptive-single.png");
    ok(whitted(
        &[
            &["render", "scenes/showcase.toml", "-o", s(&single), "--adaptive", "0.05"][..],
            &SIZE[..],
        ]
        .concat(),
    ));
    assert_eq!(
        image::open(&merged).unwrap().to_rgb8(),
        image::open(&single).unwrap().to_rgb8()
    );
}

#[test]
fn reruns_are_idempotent_and_missing_tasks_are_named() {
    let (job, tasks) = plan("rerun-job", &["--tiles", "4x2"]);
    assert_eq!(tasks, 8);
    for i in [0usize, 1, 2, 4, 5] {
        ok(whitted(&["render", "--job", s(&job), "--task", &i.to_string(), "-q"]));
    }
    let tile = job.join("tiles");
    let before: Vec<_> = std::fs::read_dir(&tile)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().modified().unwrap())
        .collect();
    let o = ok(whitted(&["render", "--job", s(&job), "--task", "1"]));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already done"));
    let after: Vec<_> = std::fs::read_dir(&tile)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().modified().unwrap())
        .collect();
    assert_eq!(before, after, "a rerun of a finished task writes nothing");
    let out = tmp("rerun.png");
    let o = whitted(&["merge", s(&job), "-o", s(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--array=3,6-7"), "{err}");
    assert!(!out.exists(), "an incomplete merge writes nothing");
    let o = whitted(&["status", s(&job)]);
    assert_eq!(o.status.code(), Some(2));
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        report.contains("done     0-2,4-5") && report.contains("missing  3,6-7"),
        "{report}"
    );
}

#[test]
fn faults_are_clear_errors() {
    let (job, tasks) = plan("fault-job", &["--tiles", "2x2"]);
    for i in 0..tasks {
        ok(whitted(&["render", "--job", s(&job), "--task", &i.to_string(), "-q"]));
    }
    let out = tmp("fault.png");
    // A task index out of range, or from a variable that is not a number, or none at all.
    for (args, env, want) in [
        (vec!["--task", "4"], vec![], "out of range"),
        (vec![], vec![("SLURM_ARRAY_TASK_ID", "x")], "not a task index"),
        (vec![], vec![], "none of WHITTED_TASK_INDEX"),
        (
            vec!["--task", "0", "--samples", "9"],
            vec![],
            "settings of its manifest",
        ),
    ] {
        let o = whitted_env(&[&["render", "--job", s(&job)][..], &args[..]].concat(), &env);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "expected '{want}' in {err}");
    }
    // A tile from another job is refused by name.
    let (other, _) = plan("other-job", &["--tiles", "2x2", "--seed", "7"]);
    ok(whitted(&["render", "--job", s(&other), "--task", "2", "-q"]));
    let name = "tiles/0_0-48_32-64.exr";
    std::fs::copy(other.join(name), job.join(name)).unwrap();
    let o = whitted(&["merge", s(&job), "-o", s(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another job") && err.contains("--array=2"), "{err}");
    assert!(!out.exists());
    // Its rerun replaces it, and the job completes.
    ok(whitted(&["render", "--job", s(&job), "--task", "2", "-q"]));
    ok(whitted(&["merge", s(&job), "-o", s(&out)]));
    // A tile with the wrong bounds (another tile's file in its place) is refused.
    std::fs::copy(job.join("tiles/0_0-48_0-32.exr"), job.join("tiles/0_48-96_0-32.exr")).unwrap();
    let o = whitted(&["merge", s(&job), "-o", s(&tmp("fault2.png"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another task") || err.contains("holds"), "{err}");
    // Manifests: missing, truncated, edited inconsistently.
    let manifest = job.join("manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let cases = [
        ("truncated", text[..text.len() / 2].to_string(), "not a job manifest"),
        ("overlap", text.replacen("\"x1\": 48", "\"x1\": 60", 1), "cover"),
        (
            "renumbered",
            text.replacen("\"index\": 1", "\"index\": 5", 1),
            "numbered",
        ),
    ];
    for (what, body, want) in cases {
        std::fs::write(&manifest, &body).unwrap();
        let o = whitted(&["merge", s(&job), "-o", s(&tmp("fault3.png"))]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains(want) && err.contains("manifest.json"),
            "{what}: expected '{want}' in {err}"
        );
    }
    std::fs::remove_file(&manifest).unwrap();
    let o = whitted(&["status", s(&job)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("manifest.json"));
    // Planning into a folder that holds a job is refused.
    let o = whitted(&[&["plan", "scenes/showcase.toml", "-o", s(&other)][..], &SIZE[..]].concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already holds a job"));
}

#[test]
fn a_task_killed_mid_render_leaves_nothing_and_its_rerun_completes() {
    let (job, _) = plan("killed-job", &["--tiles", "1x1", "--samples", "576"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["render", "--job", s(&job), "--task", "0", "-q"])
        .current_dir(common::repo())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(200));
    child.kill().unwrap();
    let _ = child.wait();
    let files: Vec<_> = std::fs::read_dir(job.join("tiles")).unwrap().collect();
    assert!(files.is_empty(), "a killed task left {files:?}");
    ok(whitted(&["render", "--job", s(&job), "--task", "0", "-q"]));
    ok(whitted(&["merge", s(&job)]));
}

/// The showcase with its camera animated: keyframes, or a turntable.
fn animated(name: &str, animation: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::repo().join("scenes/showcase.toml")).unwrap();
    let text = text.replace("\"assets/", &format!("\"{}/scenes/assets/", common::repo().display()));
    let p = tmp(name);
    std::fs::write(&p, format!("{text}\n{animation}")).unwrap();
    p
}

#[test]
fn animated_frames_render_alone_and_as_a_job_alike() {
    let scene = animated(
        "keys.toml",
        "[[animation.camera]]\nframe = 1\nposition = [0, 2, 9]\nlook_at = [0, 1, 0]\n\
         [[animation.camera]]\nframe = 3\nposition = [4, 3, 7]\nlook_at = [0, 1, 0]\nfov = 50\n",
    );
    let job = tmp("anim-job");
    let _ = std::fs::remove_dir_all(&job);
    let o = ok(whitted(
        &[&["plan", s(&scene), "-o", s(&job), "--tiles", "2x1"][..], &SIZE[..]].concat(),
    ));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "6", "3 frames of 2 tiles");
    for i in 0..6 {
        ok(whitted(&["render", "--job", s(&job), "--task", &i.to_string(), "-q"]));
    }
    let pattern = tmp("anim.####.png");
    ok(whitted(&["merge", s(&job), "-o", s(&pattern)]));
    let mut images = Vec::new();
    for f in 1..=3 {
        let alone = tmp("alone.###.png");
        ok(whitted(
            &[
                &["render", s(&scene), "--frame", &f.to_string(), "-o", s(&alone)][..],
                &SIZE[..],
            ]
            .concat(),
        ));
        let rendered = image::open(tmp(&format!("alone.{f:03}.png"))).unwrap().to_rgb8();
        let merged = image::open(tmp(&format!("anim.{f:04}.png"))).unwrap().to_rgb8();
        assert_eq!(rendered, merged, "frame {f}");
        images.push(merged);
    }
    assert_ne!(images[0], images[2], "the camera moves");
    assert_ne!(images[0], images[1], "frame 2 is between the keys");
    // Without #### a job of several frames has nowhere to put them.
    let o = whitted(&["merge", s(&job), "-o", s(&tmp("flat.png"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("####"));
}

#[test]
fn a_turntable_plans_its_frames_and_orbits() {
    let scene = animated(
        "turntable.toml",
        "[animation]\nturntable = { frames = 4, axis = [0, 1, 0] }\n",
    );
    let job = tmp("turn-job");
    let _ = std::fs::remove_dir_all(&job);
    let o = ok(whitted(
        &[&["plan", s(&scene), "-o", s(&job), "--tiles", "1x1"][..], &SIZE[..]].concat(),
    ));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "4");
    let (a, b) = (tmp("turn0.png"), tmp("turn1.png"));
    ok(whitted(
        &[&["render", s(&scene), "--frame", "0", "-o", s(&a)][..], &SIZE[..]].concat(),
    ));
    ok(whitted(
        &[&["render", s(&scene), "--frame", "1", "-o", s(&b)][..], &SIZE[..]].concat(),
    ));
    assert_ne!(image::open(&a).unwrap().to_rgb8(), image::open(&b).unwrap().to_rgb8());
    // Frame 4 is frame 0 again, one full orbit later (one sample: the pixel centres, which no
    // frame's jitter moves).
    let (c, d) = (tmp("turn0c.png"), tmp("turn4c.png"));
    ok(whitted(
        &[
            &["render", s(&scene), "--frame", "0", "--samples", "1", "-o", s(&c)][..],
            &SIZE[..],
        ]
        .concat(),
    ));
    ok(whitted(
        &[
            &["render", s(&scene), "--frame", "4", "--samples", "1", "-o", s(&d)][..],
            &SIZE[..],
        ]
        .concat(),
    ));
    let (i0, i4) = (image::open(&c).unwrap().to_rgb8(), image::open(&d).unwrap().to_rgb8());
    let differing = i0.pixels().zip(i4.pixels()).filter(|(p, q)| p != q).count();
    assert!(
        differing <= 96 * 64 / 200,
        "{differing} pixels differ after a full orbit"
    );
}

#[test]
fn lights_and_ambient_given_to_plan_are_recorded_and_rendered_by_the_tasks() {
    let extra = ["--light", "point:0,6,4:0.7", "--ambient", "0.2", "--headlight"];
    let (job, tasks) = plan("lights-job", &[&["--tiles", "2x1"][..], &extra[..]].concat());
    let manifest = std::fs::read_to_string(job.join("manifest.json")).unwrap();
    assert!(
        manifest.contains("point:0,6,4:0.7") && manifest.contains("\"headlight\": true"),
        "{manifest}"
    );
    for i in 0..tasks {
        ok(whitted(&["render", "--job", s(&job), "--task", &i.to_string()]));
    }
    ok(whitted(&["merge", s(&job), "-o", s(&tmp("lights-merged.exr"))]));
    let single = tmp("lights-single.exr");
    ok(whitted(
        &[
            &["render", "scenes/showcase.toml", "-o", s(&single)][..],
            &SIZE[..],
            &extra[..],
        ]
        .concat(),
    ));
    assert_eq!(exr_bits(&tmp("lights-merged.exr")), exr_bits(&single));
    // A task refuses lights of its own.
    let o = whitted(&["render", "--job", s(&job), "--task", "0", "--ambient", "0.5"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A copy of the showcase and its assets in a project folder of its own.
fn project(name: &str) -> PathBuf {
    let dir = tmp(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("assets")).unwrap();
    std::fs::copy(common::repo().join("scenes/showcase.toml"), dir.join("showcase.toml")).unwrap();
    for f in ["blob.obj", "knot.obj", "showcase.mtl"] {
        std::fs::copy(common::repo().join("scenes/assets").join(f), dir.join("assets").join(f)).unwrap();
    }
    dir
}

/// Plans `scene` into `job` with two tasks.
fn plan_two(scene: &Path, job: &Path) {
    let mut args = vec!["plan", s(scene), "-o", s(job), "--tiles", "2x1"];
    args.extend(SIZE);
    ok(whitted(&args));
}

#[test]
fn a_file_changed_between_tasks_is_refused_and_status_names_it() {
    let dir = project("changed-asset");
    let job = dir.join("jobs/j");
    plan_two(&dir.join("showcase.toml"), &job);
    ok(whitted(&["render", "--job", s(&job), "--task", "0", "-q"]));
    let mtl = dir.join("assets/showcase.mtl");
    let original = std::fs::read(&mtl).unwrap();
    std::fs::write(&mtl, [&original[..], b"\nNs 10\n"].concat()).unwrap();
    let o = whitted(&["render", "--job", s(&job), "--task", "1", "-q"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("showcase.mtl has changed since the job was planned"),
        "{err}"
    );
    let o = whitted(&["status", s(&job)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stdout).contains("showcase.mtl has changed"));
    // Restored, the task renders and the job merges.
    std::fs::write(&mtl, &original).unwrap();
    ok(whitted(&["render", "--job", s(&job), "--task", "1", "-q"]));
    ok(whitted(&["merge", s(&job), "-q"]));
}

#[test]
fn a_job_moved_with_its_scene_renders_and_merges_unchanged() {
    let dir = project("moved-job");
    plan_two(&dir.join("showcase.toml"), &dir.join("jobs/j"));
    let manifest = std::fs::read_to_string(dir.join("jobs/j/manifest.json")).unwrap();
    assert!(manifest.contains("\"scene\": \"../../showcase.toml\""), "{manifest}");
    let moved = tmp("moved-job-elsewhere/deeper");
    let _ = std::fs::remove_dir_all(tmp("moved-job-elsewhere"));
    std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
    std::fs::rename(&dir, &moved).unwrap();
    let job = moved.join("jobs/j");
    for task in ["0", "1"] {
        ok(whitted(&["render", "--job", s(&job), "--task", task, "-q"]));
    }
    ok(whitted(&["merge", s(&job), "-q"]));
    let single = tmp("moved-job-single.png");
    let mut args = vec!["render", "-q", "scenes/showcase.toml", "-o", s(&single)];
    args.extend(SIZE);
    ok(whitted(&args));
    assert_eq!(
        std::fs::read(job.join("showcase.png")).unwrap(),
        std::fs::read(&single).unwrap()
    );
}

/// An environment map given to `plan` on the command line is recorded relative to the job, as
/// the scene's files are: the job moved with it renders what a render of the moved scene makes.
#[test]
fn an_environment_map_given_to_plan_moves_with_the_job() {
    let dir = project("moved-sky");
    let sky = dir.join("sky.exr");
    ok(whitted(&["generate", "sky", "-o", s(&sky), "-q"]));
    let (scene, job) = (dir.join("showcase.toml"), dir.join("jobs/j"));
    let mut args = vec!["plan", s(&scene), "-o", s(&job), "--tiles", "2x1"];
    args.extend(["--environment", s(&sky)]);
    args.extend(SIZE);
    ok(whitted(&args));
    let manifest = std::fs::read_to_string(dir.join("jobs/j/manifest.json")).unwrap();
    assert!(manifest.contains("\"environment\": \"../../sky.exr\""), "{manifest}");
    let moved = tmp("moved-sky-elsewhere/deeper");
    let _ = std::fs::remove_dir_all(tmp("moved-sky-elsewhere"));
    std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
    std::fs::rename(&dir, &moved).unwrap();
    let job = moved.join("jobs/j");
    for task in ["0", "1"] {
        ok(whitted(&["render", "--job", s(&job), "--task", task, "-q"]));
    }
    ok(whitted(&["merge", s(&job), "-q"]));
    let single = tmp("moved-sky-single.png");
    let scene = moved.join("showcase.toml");
    let sky = moved.join("sky.exr");
    let mut args = vec!["render", "-q", s(&scene), "-o", s(&single), "--environment", s(&sky)];
    args.extend(SIZE);
    ok(whitted(&args));
    assert_eq!(
        std::fs::read(job.join("showcase.png")).unwrap(),
        std::fs::read(&single).unwrap()
    );
}

#[test]
fn root_maps_the_absolute_paths_a_manifest_recorded() {
    let dir = project("rooted");
    let job = dir.join("jobs/j");
    plan_two(&dir.join("showcase.toml"), &job);
    // As if planned on a machine that mounted the project at /mnt/studio/shot.
    let here = std::fs::canonicalize(&dir).unwrap();
    let path = job.join("manifest.json");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("\"../../", "\"/mnt/studio/shot/");
    std::fs::write(&path, text).unwrap();
    let o = whitted(&["render", "--job", s(&job), "--task", "0", "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/mnt/studio/shot/"));
    let root = format!("/mnt/studio/shot={}", here.display());
    for task in ["0", "1"] {
        ok(whitted(&[
            "render",
            "--job",
            s(&job),
            "--task",
            task,
            "--root",
            &root,
            "-q",
        ]));
    }
    ok(whitted(&["status", s(&job), "--root", &root]));
    ok(whitted(&["merge", s(&job), "--root", &root, "-q"]));
    assert!(job.join("showcase.png").exists());
}

/// Sends `signal` to a render of many samples a moment after it starts; returns its exit code.
fn stopped_render(signal: &str, out: &Path) -> Option<i32> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args([
            "render",
            "scenes/showcase.toml",
            "-q",
            "-o",
            s(out),
            "--samples",
            "1024",
        ])
        .current_dir(common::repo())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait().unwrap().code()
}

#[test]
fn sigterm_exits_143_and_sigint_130_writing_nothing() {
    for (signal, code) in [("-TERM", 143), ("-INT", 130)] {
        let out = tmp(&format!("stopped{signal}.png"));
        assert_eq!(stopped_render(signal, &out), Some(code), "{signal}");
        assert!(!out.exists(), "{signal} left {}", out.display());
    }
}

#[test]
fn a_render_stopped_by_sigterm_resumes_to_the_byte_identical_image() {
    let args = [
        "scenes/showcase.toml",
        "-q",
        "--samples",
        "100",
        "--width",
        "320",
        "--height",
        "200",
    ];
    let full = tmp("resume-full.png");
    ok(whitted(&[&["render", "-o", s(&full)][..], &args[..]].concat()));
    let mut stopped = 0;
    for delay_ms in [400, 1200] {
        let out = tmp(&format!("resumed-{delay_ms}.png"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_whitted"))
            .args([&["render", "-o", s(&out)][..], &args[..]].concat())
            .current_dir(common::repo())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
        match child.wait().unwrap().code() {
            Some(143) => stopped += 1,
            Some(0) => continue, // finished first: nothing to resume
            other => panic!("exit {other:?}"),
        }
        assert!(!out.exists());
        let partial = tmp(&format!("resumed-{delay_ms}.png.partial"));
        assert!(partial.is_dir());
        // Another render's checkpoint is refused, and a plain rerun does not clobber it.
        let o = whitted(
            &[
                &["render", "-o", s(&out), "--resume"][..],
                &args[..],
                &["--seed", "1"][..],
            ]
            .concat(),
        );
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("checkpoint of another render"));
        let o = whitted(&[&["render", "-o", s(&out)][..], &args[..]].concat());
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
        ok(whitted(
            &[&["render", "-o", s(&out), "--resume"][..], &args[..]].concat(),
        ));
        assert_eq!(
            std::fs::read(&out).unwrap(),
            std::fs::read(&full).unwrap(),
            "{delay_ms} ms"
        );
        assert!(!partial.exists(), "the checkpoint is removed once the image is written");
    }
    assert!(stopped > 0, "no render was stopped before it finished");
}

/// Off a terminal a long render logs at most one progress line a second, and ends at 100%.
#[test]
fn a_long_render_logs_a_progress_line_a_second_at_most() {
    let out = tmp("progress-long.png");
    let t = std::time::Instant::now();
    let o = ok(whitted(&[
        "render",
        "scenes/showcase.toml",
        "-o",
        s(&out),
        "--samples",
        "144",
        "--width",
        "320",
        "--height",
        "200",
    ]));
    let seconds = t.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&o.stderr);
    let lines = err.lines().filter(|l| l.starts_with("Progress: ")).count();
    assert!(lines as f64 <= seconds + 1.0, "{lines} lines in {seconds:.1} s: {err}");
    if lines > 0 {
        assert!(err.contains("Progress: 100%"), "the last line says it is done: {err}");
    }
    if seconds > 3.0 {
        assert!(lines > 0, "a render of {seconds:.1} s logs its progress: {err}");
    }
}

#[test]
fn plan_checks_its_job_folder_first_and_says_what_it_clamps() {
    let file = tmp("plan-over-a-file");
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    std::fs::write(&file, "not a folder").unwrap();
    for job in [file.clone(), file.join("job")] {
        let o = whitted(&["plan", "scenes/showcase.toml", "-o", s(&job)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("the job folder") && err.contains("is a file"), "{err}");
    }
    let job = tmp("plan-many-tiles");
    let _ = std::fs::remove_dir_all(&job);
    let o = ok(whitted(
        &[
            &["plan", "scenes/showcase.toml", "-o", s(&job), "--tiles", "200x2"][..],
            &SIZE[..],
        ]
        .concat(),
    ));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("200x2 tiles on a 96x64 image: 96x2 used"), "{err}");
}
