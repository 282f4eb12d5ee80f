//! The 3D replay page: scene.json against the model file, the embedded frames against the
//! trace, errors for broken folders, and the page itself played in a headless Chromium.

use crate::common::{scratch, stderr, tensile};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `tensile sim` with `args` into a fresh folder.
fn sim(name: &str, args: &[&str]) -> PathBuf {
    let dir = scratch(name);
    let mut all = vec!["sim", "-o", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = tensile(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    dir
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

/// The trace as (header, rows).
fn trace(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut rd = csv::Reader::from_path(dir.join("trace.csv")).unwrap();
    let header = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd.records().map(|r| r.unwrap().iter().map(|f| f.parse().unwrap()).collect()).collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))
}

fn ints(v: &Value) -> Vec<i64> {
    v.as_array().unwrap().iter().map(|x| x.as_i64().unwrap()).collect()
}

#[test]
fn scene_json_matches_the_model_file() {
    let dir = sim("view_scene", &["--duration", "0.2"]);
    let scene = json(&dir.join("scene.json"));
    let model: toml::Table = std::fs::read_to_string("models/icosahedron.toml").unwrap().parse().unwrap();
    let struts: Vec<Vec<i64>> = scene["struts"].as_array().unwrap().iter().map(ints).collect();
    let want: Vec<Vec<i64>> = model["struts"]["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_array().unwrap().iter().map(|x| x.as_integer().unwrap()).collect())
        .collect();
    assert_eq!(struts.len(), 6);
    assert_eq!(struts, want);
    let strings: Vec<Vec<i64>> = scene["strings"].as_array().unwrap().iter().map(ints).collect();
    assert_eq!(strings.len(), 36);
    for (i, s) in strings.iter().take(12).enumerate() {
        assert_eq!(s, &vec![-1, i as i64], "inner string {i} goes from the payload to node {i}");
    }
    let outer = model["strings"]["outer"].as_array().unwrap();
    for (j, s) in strings[12..].iter().enumerate() {
        let p: Vec<i64> = outer[j].as_array().unwrap().iter().map(|x| x.as_integer().unwrap()).collect();
        assert_eq!(s, &p, "outer string {}", j + 12);
    }
    assert_eq!(scene["strut_radius"].as_f64(), Some(0.03));
    assert_eq!(scene["payload_radius"].as_f64(), Some(0.05));
    assert_eq!(scene["up"], "y");
    // The strut indices name the trace's node columns: every strut is 1 m long (rigid).
    let (h, rows) = trace(&dir);
    for row in [&rows[0], rows.last().unwrap()] {
        for s in &struts {
            let p = |n: i64, c: &str| row[col(&h, &format!("node{n}.{c}"))];
            let d = ["x", "y", "z"].iter().map(|c| (p(s[0], c) - p(s[1], c)).powi(2)).sum::<f64>().sqrt();
            assert!((d - 1.0).abs() < 1e-3, "strut {s:?} is {d} m long");
        }
    }
    // Flat ground: zero everywhere, and the grid covers the path with a margin.
    let t = &scene["terrain"];
    assert!(ints(&t["heights"]).iter().all(|&v| v == 0));
    let (x0, cell, nx) = (t["x0"].as_f64().unwrap(), t["cell"].as_f64().unwrap(), t["nx"].as_u64().unwrap());
    let xs: Vec<f64> = rows.iter().map(|r| r[col(&h, "com.x")]).collect();
    assert!(x0 < xs.iter().cloned().fold(f64::INFINITY, f64::min) - 1.0);
    assert!(x0 + cell * (nx - 1) as f64 > xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + 1.0);
}

#[test]
fn scene_terrain_samples_the_slope() {
    let dir = sim("view_slope", &["--passive", "--duration", "0.1", "--terrain", "slope:8"]);
    let t = json(&dir.join("scene.json"))["terrain"].clone();
    let (x0, z0, cell) = (t["x0"].as_f64().unwrap(), t["z0"].as_f64().unwrap(), t["cell"].as_f64().unwrap());
    let nx = t["nx"].as_u64().unwrap() as usize;
    let heights = ints(&t["heights"]);
    assert_eq!(heights.len(), nx * t["nz"].as_u64().unwrap() as usize);
    let tan8 = (8.0f64).to_radians().tan();
    for (k, &h) in heights.iter().enumerate() {
        let x = x0 + (k % nx) as f64 * cell;
        let want = -tan8 * x * 1000.0;
        assert!((h as f64 - want).abs() <= 0.5 + 1e-9, "height at x = {x}, z = {}: {h} mm, want {want}", z0);
    }
    assert!(t["description"].as_str().unwrap().contains("slope 8"));
}

/// The JSON in `<script type="application/json" id="NAME">` of a page.
fn embedded(html: &str, name: &str) -> Value {
    let open = format!("<script type=\"application/json\" id=\"{name}\">");
    let start = html.find(&open).unwrap_or_else(|| panic!("no {name} data")) + open.len();
    let len = html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..start + len]).unwrap()
}

#[test]
fn embedded_frames_are_the_trace_rows_at_30_per_second() {
    let dir = sim("view_frames", &["--duration", "1", "--view"]);
    let html = std::fs::read_to_string(dir.join("view.html")).unwrap();
    assert!(!html.contains("{{") && !html.contains("/*{{"), "every placeholder is filled");
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"), "nothing loaded from the network");
    let f = embedded(&html, "frames");
    let (h, rows) = trace(&dir);
    let t: Vec<f64> = f["t"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let picked: Vec<usize> = f["rows"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect();
    // 60 rows per second in the trace, 30 frames per second: every second row, 0..=60.
    assert_eq!(rows.len(), 61);
    assert_eq!(picked, (0..=60).step_by(2).collect::<Vec<_>>());
    for (k, &r) in picked.iter().enumerate() {
        let row = &rows[r];
        assert!((t[k] - row[0]).abs() < 1e-6, "frame {k} at t = {} is row {r} at {}", t[k], row[0]);
        let nodes = ints(&f["nodes"][k]);
        assert_eq!(nodes.len(), 36);
        for n in 0..12 {
            for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                let v = row[col(&h, &format!("node{n}.{axis}"))];
                assert_eq!(nodes[3 * n + c], (v * 1000.0).round() as i64, "frame {k} node{n}.{axis} = {v} m");
            }
        }
        let tension = ints(&f["tension"][k]);
        for s in [0, 11, 12, 35] {
            let v = row[col(&h, &format!("string{s}.tension"))];
            assert_eq!(tension[s], (v * 10.0).round() as i64, "frame {k} string{s}.tension = {v} N");
        }
        let com = ints(&f["com"][k]);
        assert_eq!(com[0], (row[col(&h, "com.x")] * 1000.0).round() as i64);
    }
    assert_eq!(embedded(&html, "scene"), json(&dir.join("scene.json")), "the page carries scene.json as written");
}

#[test]
fn frames_are_every_kth_row_and_the_last() {
    use tensile::trace::view::{frame_rows, MAX_FRAMES};
    let at = |n: usize, dt: f64| (0..n).map(|i| i as f64 * dt).collect::<Vec<_>>();
    // 100 rows/s: every 3rd row (1/30 s ≈ 3.3 rows), then the last.
    assert_eq!(frame_rows(&at(11, 0.01)), vec![0, 3, 6, 9, 10]);
    assert_eq!(frame_rows(&at(10, 0.01)), vec![0, 3, 6, 9]);
    // Coarser than 30/s: every row.
    assert_eq!(frame_rows(&at(4, 0.1)), vec![0, 1, 2, 3]);
    assert_eq!(frame_rows(&at(1, 0.1)), vec![0]);
    // An hour at 60 rows/s stays within MAX_FRAMES.
    let hour = frame_rows(&at(216_001, 1.0 / 60.0));
    assert!(hour.len() <= MAX_FRAMES && hour.len() > MAX_FRAMES / 2, "{}", hour.len());
    assert_eq!(hour.last(), Some(&216_000));
}

#[test]
fn view_names_the_missing_or_broken_file() {
    let dir = scratch("view_broken");
    let o = tensile(&["view", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("scene.json") && stderr(&o).contains("tensile sim"), "{}", stderr(&o));
    let dir = sim("view_broken2", &["--passive", "--duration", "0.1"]);
    std::fs::write(dir.join("trace.csv"), "time,node0.x\n0,abc\n").unwrap();
    let o = tensile(&["view", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("trace.csv") && stderr(&o).contains("line 2"), "{}", stderr(&o));
    assert!(!dir.join("view.html").exists(), "no page from a broken trace");
    std::fs::write(dir.join("scene.json"), "{\"format\": 3}").unwrap();
    let o = tensile(&["view", dir.to_str().unwrap()]);
    assert!(stderr(&o).contains("scene.json") && stderr(&o).contains("re-run"), "{}", stderr(&o));
}

#[test]
fn passive_sim_writes_the_page() {
    let dir = sim("view_passive", &["--passive", "--duration", "0.5", "--view"]);
    let html = std::fs::read_to_string(dir.join("view.html")).unwrap();
    let f = embedded(&html, "frames");
    assert_eq!(f["t"].as_array().unwrap().len(), 16, "0.5 s at 30 frames/s, both ends");
    // `tensile view` on the same folder writes the same bytes.
    let o = tensile(&["-q", "view", dir.to_str().unwrap()]);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(dir.join("view.html")).unwrap(), html);
}

/// The headless browser: $TENSILE_CHROMIUM, else the first of chromium, chromium-browser,
/// google-chrome on PATH.
fn browser() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("TENSILE_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|n| std::env::split_paths(&path).map(move |d| d.join(n)))
        .find(|p| p.is_file())
}

/// Runs the browser headless on `url` with `extra` flags, killing it after 90 s; returns stdout.
fn headless(chromium: &Path, profile: &Path, url: &str, extra: &[&str]) -> String {
    let out = profile.with_extension("stdout");
    let mut child = Command::new(chromium)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run"])
        .arg("--hide-scrollbars")
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", chromium.display()));
    let deadline = Instant::now() + Duration::from_secs(90);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{} exited with {status}", chromium.display());
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{} did not finish within 90 s", chromium.display());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    std::fs::read_to_string(&out).unwrap()
}

#[test]
fn replay_page_plays_in_headless_chromium() {
    let Some(chromium) = browser() else {
        assert!(std::env::var("CI").as_deref() != Ok("true"), "CI=true: no chromium found (set TENSILE_CHROMIUM)");
        eprintln!("note: skipping the browser test: no chromium, chromium-browser or google-chrome on PATH");
        return;
    };
    let started = Instant::now();
    let dir = sim("view_browser", &["--duration", "3", "--view"]);
    let url = format!("file://{}?autoplay=1&speed=1", dir.join("view.html").canonicalize().unwrap().display());
    let status =
        page_status(&headless(&chromium, &dir.join("profile"), &url, &["--virtual-time-budget=6000", "--dump-dom"]));
    eprintln!("browser status: {status}");
    assert_eq!(status["ready"], true, "{status}");
    assert_eq!(status["errors"], Value::Array(vec![]), "JavaScript errors: {status}");
    let drawn = status["framesDrawn"].as_u64().unwrap();
    assert!(drawn >= 20, "only {drawn} frames drawn: {status}");
    assert_eq!(status["frame"], 90, "played to the last of the 91 frames: {status}");
    let shot = dir.join("shot.png");
    let flags = ["--virtual-time-budget=2000", &format!("--screenshot={}", shot.display()), "--window-size=800,600"];
    headless(&chromium, &dir.join("profile2"), &url, &flags);
    check_screenshot(&shot);
    // The status reports a script error: the same page with a failing script added.
    let html = std::fs::read_to_string(dir.join("view.html")).unwrap();
    let broken =
        html.replacen("</body>", "<script>setTimeout(function () { noSuchFunction(); }, 50);</script></body>", 1);
    std::fs::write(dir.join("broken.html"), broken).unwrap();
    let url = format!("file://{}", dir.join("broken.html").canonicalize().unwrap().display());
    let status =
        page_status(&headless(&chromium, &dir.join("profile3"), &url, &["--virtual-time-budget=1000", "--dump-dom"]));
    let errors = status["errors"].as_array().unwrap();
    assert!(errors.len() == 1 && errors[0].as_str().unwrap().contains("noSuchFunction"), "{status}");
    eprintln!("browser test: {drawn} frames drawn, {:.1} s", started.elapsed().as_secs_f64());
}

/// The page's status: the JSON in `<pre id="status">` of a dumped DOM.
fn page_status(dom: &str) -> Value {
    let start = dom.find("<pre id=\"status\"").expect("the status element") + "<pre id=\"status\"".len();
    let start = start + dom[start..].find('>').unwrap() + 1;
    let end = start + dom[start..].find("</pre>").unwrap();
    let text = dom[start..end].replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("status is not JSON ({e}): {text}"))
}

/// The screenshot shows the robot: many colours, and enough pixels of the strut colour.
fn check_screenshot(path: &Path) {
    let mut decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (800, 600));
    let channels = info.color_type.samples();
    let pixels: Vec<[u8; 3]> = buf[..info.buffer_size()].chunks(channels).map(|p| [p[0], p[1], p[2]]).collect();
    let mut colours: Vec<[u8; 3]> = pixels.iter().map(|p| [p[0] & 0xf0, p[1] & 0xf0, p[2] & 0xf0]).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 30, "the screenshot is nearly one colour ({} colours)", colours.len());
    // Struts are drawn rgb(240, 140, 0) (viewer.js STRUT); nothing else on the page is orange.
    let strut = pixels
        .iter()
        .filter(|p| (p[0] as i32 - 240).abs() < 25 && (p[1] as i32 - 140).abs() < 30 && (p[2] as i32) < 50)
        .count();
    assert!(strut > 500, "only {strut} strut-coloured pixels: no robot in the picture");
}
