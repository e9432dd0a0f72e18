//! Headless Chromium for the report tests: load a page from disk (no network), dump its DOM or
//! take a screenshot, and collect console errors.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

pub fn chromium() -> PathBuf {
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        if let Some(dir) = std::env::var_os("PATH")
            .iter()
            .flat_map(std::env::split_paths)
            .find(|dir| dir.join(name).is_file())
        {
            return dir.join(name);
        }
    }
    panic!(
        "headless Chromium is needed to check that report.html renders, but none of chromium, \
         chromium-browser, google-chrome is on PATH; install it (Debian: apt-get install -y \
         chromium)"
    );
}

/// Runs Chromium headless on a file with extra flags; returns (stdout, stderr).
pub fn browse(page: &Path, profile: &Path, extra: &[&str]) -> (String, String) {
    let mut command = Command::new(chromium());
    command
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let child = command.spawn().expect("cannot start chromium");
    let id = child.id();
    let deadline = Instant::now() + Duration::from_secs(90);
    let watcher = std::thread::spawn(move || {
        while Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(200));
            if !Path::new(&format!("/proc/{id}")).exists() {
                return;
            }
        }
        // Still running after the deadline: end this one process (started here, by its id).
        let _ = Command::new("kill").arg(id.to_string()).status();
    });
    let output = child.wait_with_output().expect("chromium did not finish");
    let _ = watcher.join();
    assert!(
        output.status.success(),
        "chromium failed ({}): {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    (
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

pub fn console_errors(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| {
            l.contains("CONSOLE")
                || l.contains("Uncaught")
                || l.contains("Failed to load resource")
                || l.contains("net::ERR_")
        })
        .collect()
}

/// Loads `page` and checks what every report must satisfy: no console error, every named
/// figure present with its SVG, and a screenshot that is not blank.
pub fn assert_renders(page: &Path, work: &Path, figures: &[&str]) {
    let (dom, stderr) = browse(page, &work.join("profile-dom"), &["--dump-dom"]);
    assert!(
        console_errors(&stderr).is_empty(),
        "{:?}",
        console_errors(&stderr)
    );
    for name in figures {
        let marker = format!("<figure class=\"plot\" id=\"figure-{name}\">");
        let at = dom
            .find(&marker)
            .unwrap_or_else(|| panic!("plot `{name}` missing from the rendered page"));
        let end = at + dom[at..].find("</figure>").unwrap();
        assert!(dom[at..end].contains("<svg"), "plot `{name}` has no SVG");
    }
    let shot = work.join("shot.png");
    let (_, stderr) = browse(
        page,
        &work.join("profile-shot"),
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1200,2400",
            "--hide-scrollbars",
        ],
    );
    assert!(
        console_errors(&stderr).is_empty(),
        "{:?}",
        console_errors(&stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    let channels = info.color_type.samples();
    let pixels = &pixels[..info.buffer_size()];
    let total = pixels.len() / channels;
    let ink = pixels
        .chunks(channels)
        .filter(|p| p[..3].iter().any(|v| *v < 200))
        .count();
    assert!(
        ink * 100 > total,
        "the screenshot is blank: {ink} of {total} pixels are not white"
    );
}
