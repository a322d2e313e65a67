// The web app in real headless Chromium (Debian's, WebGL2 through SwiftShader):
// it draws, logs no errors, its JS API calibrates, and nothing leaves 127.0.0.1.
// Needs `cargo xtask build-web` first (dist/); `cargo xtask test` does both.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { chromium } from 'playwright-core';
import { useApp, openApp, renderedStats, answerLesson, root, dist, artifacts, NOISE, base, browser, dropFiles } from './harness.mjs';

useApp();

test('the app draws, calibrates through the JS API and stays on 127.0.0.1', async () => {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  const requests = [];
  page.on('console', (m) => {
    if (m.type() === 'error' && !NOISE.some((re) => re.test(m.text()))) errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => requests.push(r.url()));

  await page.goto(base + '/', { waitUntil: 'load' });
  await page.waitForFunction(() => window.fingercalReady || window.fingercalError, null, { timeout: 90_000 });
  assert.equal(await page.evaluate(() => window.fingercalError ?? null), null);
  const backend = await page.evaluate(() => window.fingercal.backend());
  console.log(`backend: ${backend}`);
  // Time from navigation to the first frame (performance.now() is measured from navigation start).
  await page.waitForFunction(() => JSON.parse(window.fingercal.frame_stats_json()).frames > 0, null, { timeout: 30_000 });
  const firstFrame = JSON.parse(await page.evaluate(() => window.fingercal.frame_stats_json())).first_frame_at_ms;
  assert.ok(firstFrame > 0, `first frame at ${firstFrame}`);
  console.log(`time to first frame: ${firstFrame.toFixed(0)} ms`);
  // 0.73 s on this 2-core machine with the lesson's questions (issue 27: within 1.5 s).
  assert.ok(firstFrame <= 1500, `the first frame came at ${firstFrame.toFixed(0)} ms, over 1.5 s`);
  const layout = async () => JSON.parse(await page.evaluate(() => window.fingercal.layout_json()));
  const centre = (r) => [r.x + r.w / 2, r.y + r.h / 2];

  // Load the sample through the API, then step three times: RMS falls.
  const csv = fs.readFileSync(path.join(root, 'assets/trial1.csv'), 'utf8');
  await page.evaluate((text) => window.fingercal.load_trial_csv(text), csv);
  const report = async () => JSON.parse(await page.evaluate(() => window.fingercal.report_json()));
  const r0 = await report();
  assert.equal(r0.iterations, 0);
  const rms = [r0.rms_mm];
  for (let i = 0; i < 3; i++) {
    assert.equal(await page.evaluate(() => window.fingercal.step()), true);
    rms.push((await report()).rms_mm);
  }
  assert.ok(rms[1] < rms[0] && rms[3] <= rms[1], `RMS should fall: ${rms}`);
  const stop = await page.evaluate(() => window.fingercal.run());
  const done = await report();
  assert.equal(done.converged, true, stop);
  assert.ok(done.rms_mm < r0.rms_mm && done.vaf_percent > 99, JSON.stringify({ rms: done.rms_mm, vaf: done.vaf_percent }));

  // The SVD of Table 2 through the JS API: 12 planar singular values, 3 of
  // them numerically zero, and unit-norm right singular vectors.
  const analysis = JSON.parse(await page.evaluate(() => window.fingercal.analysis_json()));
  const sv = analysis.planar.singular_values;
  assert.equal(sv.length, 12);
  assert.equal(sv.filter((s) => s <= 1e-12 * sv[0]).length, 3, JSON.stringify(sv));
  for (const section of [analysis.planar, analysis.identified]) {
    assert.equal(section.right_singular_vectors.length, section.parameters.length);
    for (const v of section.right_singular_vectors) {
      const norm = Math.hypot(...v);
      assert.ok(Math.abs(norm - 1) < 1e-9, `|v| = ${norm}`);
    }
  }

  // Export report JSON (the button in the data panel, found by name) is a download in the browser.
  const exportButton = (await layout()).export_report;
  assert.ok(exportButton && exportButton.w > 0, JSON.stringify(await layout()));
  const [download] = await Promise.all([
    page.waitForEvent('download', { timeout: 10_000 }),
    page.mouse.click(...centre(exportButton)),
  ]);
  assert.equal(download.suggestedFilename(), 'fingercal-report.json');
  const exported = JSON.parse(fs.readFileSync(await download.path(), 'utf8'));
  assert.equal(exported.converged, true);

  // Dropping a file on the canvas loads it (here the first 120 poses of trial 2).
  const dropped = fs.readFileSync(path.join(root, 'assets/trial2.csv'), 'utf8').split('\n');
  const header = dropped.findIndex((l) => l.startsWith('t,'));
  const small = dropped.slice(0, header + 121).join('\n') + '\n';
  await page.evaluate((text) => {
    const dt = new DataTransfer();
    dt.items.add(new File([text], 'dropped.csv', { type: 'text/csv' }));
    const canvas = document.getElementById('fingercal_canvas');
    for (const type of ['dragenter', 'dragover', 'drop']) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, small);
  await page.waitForFunction(() => JSON.parse(window.fingercal.report_json()).poses === 120, null, { timeout: 10_000 });
  assert.equal((await report()).iterations, 0);
  await page.evaluate((text) => window.fingercal.load_trial_csv(text), csv);
  await page.evaluate(() => window.fingercal.run());

  // A bad file is refused with its message; the loaded trial stays.
  const bad = await page.evaluate(() => {
    try { window.fingercal.load_trial_csv('t,theta2,theta3,theta4,x,y,z\n0,0.1,abc,0.1,1,2,3\n'); return null; } catch (e) { return String(e); }
  });
  assert.match(bad, /trial\.csv:2:/);
  assert.equal((await report()).iterations, done.iterations);

  // Animated runs: every frame takes one step and redraws all views.
  await page.evaluate(() => window.fingercal.reset_frame_stats());
  for (let run = 0; run < 4; run++) {
    await page.evaluate(() => { window.fingercal.reset(); window.fingercal.run_animated(); });
    await page.waitForFunction(() => !JSON.parse(window.fingercal.frame_stats_json()).running, null, { timeout: 60_000 });
    assert.equal((await report()).converged, true);
  }
  const stats = JSON.parse(await page.evaluate(() => window.fingercal.frame_stats_json()));
  const summary = (values) => {
    const v = [...values].sort((a, b) => a - b);
    const q = (f) => v[Math.round((v.length - 1) * f)];
    return { n: v.length, median: q(0.5), p90: q(0.9), max: v.at(-1) };
  };
  const ui = summary(stats.step_frames_ms);
  const cpu = summary(stats.step_frames_cpu_ms);
  // Reported as figures, not judged against a frame budget: the time depends on the machine.
  console.log(`step frames, 500 poses (ms): ui ${JSON.stringify(ui)}; whole frame CPU ${JSON.stringify(cpu)}`);
  assert.ok(ui.n >= 16 && cpu.n >= 12, `too few step frames: ${ui.n}, ${cpu.n}`);
  assert.ok(Number.isFinite(ui.median) && Number.isFinite(cpu.median));

  // A full solve inside the browser, timed by the engine over a reset copy.
  const solve = JSON.parse(await page.evaluate(() => window.fingercal.time_solve_json(50)));
  console.log(`solve in the browser, 500 poses: ${JSON.stringify(solve)}`);
  assert.equal(solve.stop_reason, 'converged');
  assert.equal(solve.runs, 50);
  assert.ok(solve.mean_solve_s > 0 && solve.median_solve_s >= solve.best_solve_s);

  // The canvas has drawn content.
  const st = await renderedStats(page, 'browser.png');
  console.log(`screenshot: ${JSON.stringify(st)}`);
  assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page? ${JSON.stringify(st)}`);

  assert.deepEqual(errors, []);
  const outside = requests.filter((u) => !u.startsWith(base) && !u.startsWith('data:') && !u.startsWith('blob:'));
  assert.deepEqual(outside, [], 'requests left 127.0.0.1');
  await page.close();
});

// Judging a fit in the browser: the robust fit and hold-out through the JS
// API, and the "Is the fit good?" panel used with the mouse at three sizes.
test('robust fit, hold-out, outliers and compare work through the API and the mouse', async () => {
  const { page, errors, api, frames, report, layout, centre } = await openApp();

  // Linear fit first, then Huber with 30 % held out.
  await api('run');
  const linear = await report();
  await api('set_options_json', '{"loss":"huber","holdout":0.3,"seed":3}');
  assert.equal((await report()).iterations, 0, 'new options start over');
  assert.equal(await api('run'), 'converged');
  const robust = await report();
  assert.equal(robust.loss, 'huber');
  assert.ok(robust.loss_scale_mm > 1 && robust.loss_scale_mm < 20, `scale ${robust.loss_scale_mm}`);
  assert.equal(robust.validation.test_poses.length, 150);
  assert.equal(robust.validation.train_poses.length, 350);
  assert.equal(robust.fit_poses, 350);
  const { train_rms_mm: train, test_rms_mm: testRms } = robust.validation;
  console.log(`browser: linear RMS ${linear.rms_mm.toFixed(4)} mm; huber train ${train.toFixed(4)} mm, test ${testRms.toFixed(4)} mm, ${robust.outliers.length} outliers above ${robust.outlier_threshold_mm.toFixed(3)} mm`);
  assert.ok(testRms > 0.8 * train && testRms < 1.25 * train, `${train} ${testRms}`);
  assert.ok(robust.inlier_rms_mm < robust.rms_mm);
  const rows = (await api('residuals_csv')).trim().split('\n');
  assert.equal(rows[0], 'pose,t,ex,ey,ez,norm,weight,outlier,set');
  assert.equal(rows.length, 501);
  assert.equal(rows.filter((r) => r.endsWith(',test')).length, 150);
  // A bad option throws and changes nothing.
  const bad = await page.evaluate(() => { try { window.fingercal.set_options_json('{"loss":"tukey"}'); return null; } catch (e) { return String(e); } });
  assert.match(bad, /`loss` must be linear, huber or cauchy, not `tukey`/);
  assert.equal((await report()).iterations, robust.iterations);

  // Exclude the worst pose: it refits at once without it.
  const worst = robust.outliers[0] ?? 0;
  await api('exclude_pose', worst, true);
  const excluded = await report();
  assert.deepEqual(excluded.excluded_poses, [worst]);
  assert.equal(excluded.converged, true);
  assert.equal(excluded.fit_poses, robust.validation.test_poses.includes(worst) ? 350 : 349);
  await api('exclude_pose', worst, false);

  // Compare with trial 2: 9 parameters with their standard errors.
  await api('compare_sample', 1);
  const cmp = JSON.parse(await api('compare_json'));
  assert.equal(cmp.parameters.length, 9);
  assert.ok(cmp.parameters.every((p) => p.std_error > 0 && typeof p.significant === 'boolean'));
  assert.ok(cmp.a.rms_at_other_mm > cmp.a.rms_mm);

  // The mouse: open the panel, click the worst pose in the list and a point of Fig. 10.
  for (const [w, h] of [[1024, 600], [1280, 800], [1920, 1080]]) {
    await page.setViewportSize({ width: w, height: h });
    await frames(4);
    let l = await layout();
    if (!l.worst_pose_0) {
      await page.mouse.click(l.fit_check_header.x + 30, l.fit_check_header.y + l.fit_check_header.h / 2);
      await frames(4);
      l = await layout();
    }
    assert.ok(l.worst_pose_0, `the panel opened at ${w}x${h}`);
    const side = l.fit_check_header;
    // The list may be below the fold at small sizes: scroll the side panel to it.
    await page.mouse.move(side.x + 100, Math.min(side.y + 40, h - 20));
    for (let i = 0; i < 10 && (l.worst_pose_0.y + l.worst_pose_0.h > h - 10); i++) {
      await page.mouse.wheel(0, 200);
      await frames(3);
      l = await layout();
    }
    await page.mouse.click(...centre(l.worst_pose_0));
    await frames(3);
    const picked = await api('selected_pose');
    const residuals = (await api('residuals_csv')).trim().split('\n').slice(1).map((r) => Number(r.split(',')[5]));
    const maxNorm = Math.max(...residuals);
    assert.equal(residuals[picked], maxNorm, `the worst pose is selected at ${w}x${h}`);
    // Fig. 10: a click mid-plot selects a pose mid-trial.
    const e = l.errors;
    await page.mouse.click(e.x + e.w / 2, e.y + e.h / 2);
    await frames(3);
    const t = Number((await api('residuals_csv')).trim().split('\n')[1 + (await api('selected_pose'))].split(',')[1]);
    assert.ok(t > 5 && t < 15, `t = ${t} at ${w}x${h}`);
    // Drag and scroll the finger view: it keeps its size.
    const v = l.finger_view;
    await page.mouse.move(...centre(v));
    await page.mouse.down();
    await page.mouse.move(v.x + v.w / 2 + 80, v.y + v.h / 2 + 30, { steps: 5 });
    await page.mouse.up();
    await page.mouse.wheel(0, -240);
    await frames(4);
    const after = (await layout()).finger_view;
    assert.ok(Math.abs(after.w - v.w) < 2 && Math.abs(after.h - v.h) < 2, `view resized: ${JSON.stringify([v, after])}`);
    if (w === 1920) {
      // Export residuals CSV is a download of the same file.
      const button = (await layout()).export_residuals;
      const [download] = await Promise.all([
        page.waitForEvent('download', { timeout: 10_000 }),
        page.mouse.click(...centre(button)),
      ]);
      assert.equal(download.suggestedFilename(), 'fingercal-residuals.csv');
      const text = fs.readFileSync(await download.path(), 'utf8');
      assert.equal(text, await api('residuals_csv'));
    }
    const st = await renderedStats(page, `browser-fit-check-${w}x${h}.png`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page at ${w}x${h}? ${JSON.stringify(st)}`);
  }
  assert.deepEqual(errors, []);
  await page.close();
});

// Noisy angles: errors in variables through the API, then the views it
// touched driven with the mouse at four sizes, and the Monte Carlo window's
// two estimators side by side.
test('errors in variables: the estimator switch, both fits side by side and Monte Carlo', async () => {
  const { page, errors, api, frames, until, report, layout, centre } = await openApp();
  await api('run');
  const ls = await report();
  await api('set_options_json', '{"estimator":"eiv"}');
  assert.equal(await api('run'), 'converged');
  const eiv = await report();
  assert.equal(eiv.estimator, 'eiv');
  assert.equal(eiv.input_noise_rad.theta2, 0.035);
  assert.ok(eiv.chi2_per_dof > 0.9 && eiv.chi2_per_dof < 1.1, `χ²/dof ${eiv.chi2_per_dof}`);
  assert.equal(eiv.outlier_rule, 'noise_model');
  assert.ok(Math.abs(eiv.parameters.d2.value - ls.parameters.d2.value) > ls.parameters.d2.std_error);
  const header = (await api('residuals_csv')).split('\n')[0];
  assert.ok(header.endsWith('dq_base,dq_theta2,dq_theta3,dq_theta4'), header);
  console.log(`browser EIV: d2 ${eiv.parameters.d2.value.toFixed(3)} ± ${eiv.parameters.d2.std_error.toFixed(3)} mm (least squares ${ls.parameters.d2.value.toFixed(3)}), χ²/dof ${eiv.chi2_per_dof.toFixed(3)}`);
  // A wrong noise value throws and keeps the fit.
  const bad = await page.evaluate(() => { try { window.fingercal.set_options_json('{"input_noise":-1}'); return null; } catch (e) { return String(e); } });
  assert.match(bad, /`input_noise` must be a number >= 0 \(rad\)/);
  assert.equal((await report()).iterations, eiv.iterations);
  // Type a σ as a user does: click theta4's field, type over it, Enter.
  await frames(3);
  const field = (await layout()).noise_theta4;
  assert.ok(field, `the noise model shows theta4: ${JSON.stringify(Object.keys(await layout()))} ${(await report()).estimator}`);
  await page.mouse.click(...centre(field));
  await frames(2);
  await page.keyboard.press('Control+A');
  await page.keyboard.type('0.02');
  await frames(2);
  await renderedStats(page, 'browser-eiv-typing.png');
  await page.keyboard.press('Enter');
  await until('the typed σ', () => JSON.parse(window.fingercal.report_json()).input_noise_rad.theta4 === 0.02);
  assert.equal(await api('run'), 'converged');
  const typed = await report();
  console.log(`browser EIV, theta4 σ typed as 0.02 rad: χ²/dof ${typed.chi2_per_dof.toFixed(3)} (0.035 rad: ${eiv.chi2_per_dof.toFixed(3)})`);
  assert.ok(typed.chi2_per_dof > eiv.chi2_per_dof, "a σ below the data's noise raises χ²/dof");

  for (const [w, h] of [[768, 1024], [1024, 600], [1280, 800], [1920, 1080]]) {
    await page.setViewportSize({ width: w, height: h });
    await frames(4);
    let l = await layout();
    assert.ok(l.estimator, `the estimator switch is drawn at ${w}x${h}`);
    // The side panel scrolls to the parameter table's switch when it is below the fold.
    await page.mouse.move(l.estimator.x + 40, Math.min(l.estimator.y + 10, h - 20));
    for (let i = 0; i < 12 && (!l.both_estimators || l.both_estimators.y + l.both_estimators.h > h - 10); i++) {
      await page.mouse.wheel(0, 250);
      await frames(3);
      l = await layout();
    }
    if (!l.estimators_side_by_side) {
      await page.mouse.click(...centre(l.both_estimators));
      await until('the side-by-side table', () => JSON.parse(window.fingercal.layout_json()).estimators_side_by_side);
      l = await layout();
    }
    assert.ok(l.estimators_side_by_side.w > 100, `the table is drawn at ${w}x${h}`);
    // Drag the finger view: the corrected linkage is part of the scene and the view keeps its size.
    const v = l.finger_view;
    await page.mouse.move(...centre(v));
    await page.mouse.down();
    await page.mouse.move(v.x + v.w / 2 - 60, v.y + v.h / 2 + 20, { steps: 4 });
    await page.mouse.up();
    await frames(3);
    const st = await renderedStats(page, `browser-eiv-${w}x${h}.png`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page at ${w}x${h}? ${JSON.stringify(st)}`);
    await page.mouse.move(l.estimator.x + 40, Math.min(l.estimator.y + 10, h - 20));
    await page.mouse.wheel(0, -3000);
    await frames(2);
  }

  // Monte Carlo with each estimator on the same 20 trials.
  await page.setViewportSize({ width: 1280, height: 800 });
  for (const estimator of ['ls', 'eiv']) {
    await api('start_montecarlo', JSON.stringify({ trials: 20, poses: 300, init_error: 0.1, seed: 5, estimator }));
    await until(`the ${estimator} Monte Carlo`, () => { const s = JSON.parse(window.fingercal.montecarlo_json()); return !s.running && s.result; });
  }
  const both = JSON.parse(await api('montecarlo_json')).by_estimator;
  assert.deepEqual(Object.keys(both).sort(), ['eiv', 'ls']);
  const bias = (e) => both[e].parameters.d2.mean_error;
  console.log(`browser Monte Carlo, 20 trials: d2 bias least squares ${bias('ls').toFixed(3)} mm, errors in variables ${bias('eiv').toFixed(3)} mm`);
  assert.ok(bias('ls') < -0.3 && Math.abs(bias('eiv')) < 0.3, `${bias('ls')} ${bias('eiv')}`);
  // The pointer off every widget: no tooltip over the table in the picture.
  await page.mouse.move(2, 790);
  await frames(3);
  const st = await renderedStats(page, 'browser-eiv-montecarlo.png');
  assert.ok(st.variance > 100, JSON.stringify(st));
  assert.deepEqual(errors, []);
  await page.close();
});

// Monte Carlo in the browser: 200 trials of 500 poses from the window's Run
// button, in chunks across frames; the page keeps drawing meanwhile.
test('Monte Carlo runs in chunks without freezing the page', async () => {
  const { page, errors, frames, layout, centre } = await openApp();
  await frames(3);
  await page.mouse.click(...centre((await layout()).mc_open));
  await frames(4);
  const run = (await layout()).mc_run;
  assert.ok(run, 'the Monte Carlo window shows its Run button');
  await page.evaluate(() => window.fingercal.reset_frame_stats());
  const framesBefore = JSON.parse(await page.evaluate(() => window.fingercal.frame_stats_json())).frames;
  await page.mouse.click(...centre(run));
  await page.waitForFunction(() => {
    const s = JSON.parse(window.fingercal.montecarlo_json());
    return !s.running && s.result;
  }, null, { timeout: 120_000, polling: 100 });
  const mc = JSON.parse(await page.evaluate(() => window.fingercal.montecarlo_json()));
  const stats = JSON.parse(await page.evaluate(() => window.fingercal.frame_stats_json()));
  const drawn = stats.frames - framesBefore;
  console.log(`Monte Carlo in the browser: ${mc.result.trials} trials of 500 poses in ${mc.seconds.toFixed(2)} s over ${drawn} frames (longest ui ${stats.max_ui_ms.toFixed(1)} ms), converged ${mc.result.converged}`);
  // The same 200 trials blocking, outside the frames: the compute alone.
  const blocking = JSON.parse(await page.evaluate(() => window.fingercal.time_montecarlo_json(200)));
  console.log(`Monte Carlo compute alone: ${JSON.stringify(blocking)}`);
  assert.equal(blocking.converged, mc.result.converged);
  assert.equal(mc.result.trials, 200);
  assert.equal(mc.cancelled, false);
  assert.ok(mc.result.converged >= 195, `${mc.result.converged} converged`);
  const h = mc.result.parameters.d3.histogram.counts.reduce((a, b) => a + b, 0);
  assert.equal(h, mc.result.converged);
  // Never frozen: the run spans several frames and none of our frames is long.
  // The frame rate itself is SwiftShader's and the machine's (a loaded CI
  // machine drew 11 frames in 11.4 s with the longest ui at 286 ms), so it is
  // reported above, not asserted.
  assert.ok(drawn >= 3, `only ${drawn} frames in ${mc.seconds} s`);
  assert.ok(stats.max_ui_ms < 400, `a frame took ${stats.max_ui_ms} ms`);
  // Cancel stops a long run and keeps what it did.
  await page.evaluate(() => window.fingercal.start_montecarlo('{"trials": 20000, "poses": 500}'));
  await frames(5);
  await page.evaluate(() => window.fingercal.cancel_montecarlo());
  const cancelled = JSON.parse(await page.evaluate(() => window.fingercal.montecarlo_json()));
  assert.equal(cancelled.running, false);
  assert.equal(cancelled.cancelled, true);
  assert.ok(cancelled.result.trials > 0 && cancelled.result.trials < 20000);
  const st = await renderedStats(page, 'browser-montecarlo.png');
  assert.ok(st.variance > 100, JSON.stringify(st));
  assert.deepEqual(errors, []);
  await page.close();
});

// Experiment design and another chain: Select poses with the mouse, then the
// planar arm's model through the API, the views dragged and scrolled at three sizes.
test('select poses, load another model, and use the views at three sizes', async () => {
  const { page, errors, api, frames, until, layout, centre } = await openApp();
  await frames(3);
  await page.mouse.click(...centre((await layout()).select_header));
  await until('the Select poses button', () => 'select_poses' in JSON.parse(window.fingercal.layout_json()));
  await frames(2);
  await page.mouse.click(...centre((await layout()).select_poses));
  await until('a selection', () => window.fingercal.selection_json() !== 'null');
  const sel = JSON.parse(await api('selection_json'));
  assert.equal(sel.poses.length, 30);
  assert.ok(sel.value > sel.random_median, JSON.stringify(sel));
  await page.mouse.click(...centre((await layout()).calibrate_on_selection));
  await until('the fit on the selection', () => JSON.parse(window.fingercal.report_json()).fit_poses === 30);
  const fitted = JSON.parse(await api('report_json'));
  assert.equal(fitted.fit_poses, 30);
  assert.equal(fitted.validation.test_poses.length, 470);
  // Another chain: the arm's model; the finger trial does not fit it, so one is simulated.
  const armModel = fs.readFileSync(path.join(root, 'assets/planar_arm.json'), 'utf8');
  await api('load_model_json', armModel);
  assert.equal(await api('run'), 'converged');
  const arm = JSON.parse(await api('report_json'));
  assert.ok(arm.parameters.a1 && !arm.parameters.theta2, 'the arm parameters are reported');
  const bad = await page.evaluate(() => { try { window.fingercal.load_model_json('{"links": ['); return null; } catch (e) { return String(e); } });
  assert.match(bad, /model\.json:1:/);
  for (const [w, h] of [[1024, 600], [1280, 800], [1920, 1080]]) {
    await page.setViewportSize({ width: w, height: h });
    await frames(4);
    const v = (await layout()).finger_view;
    await page.mouse.move(...centre(v));
    await page.mouse.down();
    await page.mouse.move(v.x + v.w / 2 - 60, v.y + v.h / 2 + 40, { steps: 5 });
    await page.mouse.up();
    await page.mouse.wheel(0, 240);
    // Scroll the side panel, as a user looks for the parameter table.
    await page.mouse.move(100, h - 100);
    await page.mouse.wheel(0, 400);
    await frames(4);
    const after = (await layout()).finger_view;
    assert.ok(Math.abs(after.w - v.w) < 2 && Math.abs(after.h - v.h) < 2, `view resized at ${w}x${h}`);
    // Pan Fig. 9 by a drag, then double-click it back: the layout holds.
    const e = (await layout()).endpoint;
    await page.mouse.move(...centre(e));
    await page.mouse.down();
    await page.mouse.move(e.x + e.w * 0.3, e.y + e.h * 0.6, { steps: 6 });
    await page.mouse.up();
    await page.mouse.dblclick(...centre(e));
    await frames(4);
    const l2 = await layout();
    assert.ok(Math.abs(l2.endpoint.w - e.w) < 2 && Math.abs(l2.endpoint.h - e.h) < 2, `Fig. 9 resized at ${w}x${h}`);
    assert.ok(Math.abs(l2.finger_view.h - v.h) < 2, `the finger view moved at ${w}x${h}`);
    const st = await renderedStats(page, `browser-arm-${w}x${h}.png`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page at ${w}x${h}? ${JSON.stringify(st)}`);
  }
  assert.deepEqual(errors, []);
  await page.close();
});

// Teaching mode: a link's state, the singular-vector explorer (clicked in
// Table 2, animated, timed), the lesson, and the views at three sizes.
test('a link state, the singular-vector explorer and the lesson', async () => {
  const app = await openApp('#trial=trial2&method=gn&scaling=column&iter=3&sv=12&colour=red');
  const { page, errors, api, frames, report, layout, centre } = app;
  await frames(4);
  const r = await report();
  assert.equal(r.method, 'gn');
  assert.equal(r.scaling, 'column');
  assert.equal(r.iterations, 3);
  assert.equal(r.poses, 500);
  assert.match(await page.evaluate(() => location.hash), /trial=trial2/);
  const ex = JSON.parse(await api('explorer_json'));
  assert.equal(ex.selected.set, 'planar');
  assert.equal(ex.selected.k, 12);
  // The hash follows the state (replaceState), without a reload.
  await api('step');
  await frames(3);
  assert.match(await page.evaluate(() => location.hash), /iter=4/);
  assert.match(await page.evaluate(() => location.hash), /method=gn/);
  // analysis_json: 12 planar singular values, 3 of them numerically zero, unit vectors.
  const a = JSON.parse(await api('analysis_json'));
  assert.equal(a.planar.singular_values.length, 12);
  const s1 = a.planar.singular_values[0];
  assert.equal(a.planar.singular_values.filter((s) => s <= 1e-12 * s1).length, 3);
  for (const v of [...a.planar.right_singular_vectors, ...a.identified.right_singular_vectors]) {
    assert.ok(Math.abs(Math.hypot(...v) - 1) < 1e-9);
  }
  // A click on sigma_10 in the Table 2 plot opens the explorer on that null vector.
  await page.mouse.click(...centre((await layout()).sv_planar_10));
  await frames(3);
  const null10 = JSON.parse(await api('explorer_json'));
  assert.equal(null10.selected.k, 10);
  assert.equal(null10.selected.numerically_zero, true);
  assert.ok(null10.selected.joints_max_mm > 5 && null10.selected.trace_rms_mm < 1e-6, JSON.stringify(null10.selected));
  assert.match(await page.evaluate(() => location.hash), /sv=10/);
  // The frame time while the linkage animates along v10 on the 500-pose trial.
  await api('reset_frame_stats');
  // As many frames as it takes this machine to draw 8, not a fixed time.
  const t0 = Date.now();
  await page.waitForFunction(() => JSON.parse(window.fingercal.frame_stats_json()).frames_ms.length >= 8, null, { timeout: 120_000, polling: 250 });
  const fs1 = JSON.parse(await api('frame_stats_json'));
  const q = (xs, p) => { const v = [...xs].sort((x, y) => x - y); return v.length ? v[Math.round((v.length - 1) * p)] : null; };
  console.log(`explorer animating: ${fs1.frames_ms.length} frames in ${((Date.now() - t0) / 1000).toFixed(1)} s; ui median ${q(fs1.frames_ms, 0.5)?.toFixed(2)} ms, p90 ${q(fs1.frames_ms, 0.9)?.toFixed(2)} ms; whole-frame CPU median ${q(fs1.frames_cpu_ms, 0.5)?.toFixed(2)} ms, p90 ${q(fs1.frames_cpu_ms, 0.9)?.toFixed(2)} ms`);
  assert.ok(fs1.frames_ms.length >= 8, 'the animation keeps drawing');
  const phase1 = JSON.parse(await api('explorer_json')).phase;
  await page.waitForTimeout(300);
  assert.notEqual(JSON.parse(await api('explorer_json')).phase, phase1, 'the linkage moves');
  // Pause holds it.
  await page.mouse.click(...centre((await layout()).sv_pause));
  await frames(3);
  const held = JSON.parse(await api('explorer_json'));
  assert.equal(held.paused, true);
  // A bad k from the API is refused and leaves the selection.
  const bad = await page.evaluate(() => { try { window.fingercal.select_singular_value('identified', 40); return null; } catch (e) { return String(e); } });
  assert.match(bad, /1 to 9/);
  // The lesson from the menu: each question skipped, Next, then Try it.
  await page.mouse.click(...centre((await layout()).lesson_open));
  await frames(3);
  // Model reduction is step 6 (after the model, DH against Hayati, the data, the Jacobian, SVD).
  for (let k = 0; k < 5; k++) {
    await answerLesson(app, { skip: true });
    await page.mouse.click(...centre((await layout()).lesson_next));
    await frames(3);
  }
  assert.match(await page.evaluate(() => location.hash), /lesson=6/);
  await answerLesson(app, { skip: true });
  await page.mouse.click(...centre((await layout()).lesson_try));
  await frames(4);
  const reduced = await report();
  assert.equal(reduced.iterations, 0, 'Model reduction removes a parameter, which starts the solve over');
  assert.equal(Object.values(reduced.parameters).filter((p) => p.identified).length, 11, 'm goes first: 12 -> 11');
  assert.ok((await layout()).reduction_step, 'the row is explained');
  // Opening the lesson started a fresh app: the explorer, open before, is not.
  assert.equal(JSON.parse(await api('explorer_json')).selected, null);
  await api('select_singular_value', 'identified', 1);
  await frames(3);
  // Drag, scroll and type in the views at three sizes: the finger view and
  // the explorer keep their size, and nothing is cut off.
  for (const [w, h] of [[1024, 600], [1280, 800], [1920, 1080]]) {
    await page.setViewportSize({ width: w, height: h });
    await frames(4);
    const l = await layout();
    const v = l.finger_view;
    await page.mouse.move(...centre(v));
    await page.mouse.down();
    await page.mouse.move(v.x + v.w / 2 - 60, v.y + v.h / 2 + 40, { steps: 5 });
    await page.mouse.up();
    await page.mouse.move(...centre(v));
    await page.mouse.wheel(0, 240);
    await page.mouse.click(...centre(l.sv_k));
    await page.keyboard.press('Control+A');
    await page.keyboard.type('11');
    await page.keyboard.press('Enter');
    await frames(4);
    const after = await layout();
    assert.ok(Math.abs(after.finger_view.h - v.h) < 2 && Math.abs(after.finger_view.w - v.w) < 2, `view resized at ${w}x${h}`);
    assert.ok(after.explorer.x + after.explorer.w <= w + 1 && after.finger_view.h > 100, `cut off at ${w}x${h}`);
    assert.equal(JSON.parse(await api('explorer_json')).selected.k, 11, `typed k at ${w}x${h}`);
    const st = await renderedStats(page, `browser-teaching-${w}x${h}.png`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page at ${w}x${h}? ${JSON.stringify(st)}`);
  }
  // Finish the reduction the lesson started (rank deficient until then).
  const sideScroll = async (dy) => { await page.mouse.move(150, 500); await page.mouse.wheel(0, dy); await frames(4); };
  // Into sight first: the lesson sits above the panels and pushes them down.
  for (let i = 0; i < 20; i++) {
    const l = await layout();
    const top = l.lesson ? l.lesson.y + l.lesson.h + 8 : 60;
    const r = l.reduce_all;
    if (r && r.y > top && r.y + r.h < page.viewportSize().height - 10) break;
    await sideScroll(r && r.y <= top ? -150 : 150);
  }
  await page.mouse.click(...centre((await layout()).reduce_all));
  await frames(3);
  assert.equal(Object.values((await report()).parameters).filter((p) => p.identified).length, 9);
  // Keep as ghost, then another method and scaling: the two runs overlay.
  await api('reset');
  assert.equal(await api('run'), 'converged');
  // Up to the solver controls, as a user scrolls the side panel.
  await sideScroll(-3000);
  await page.mouse.click(...centre((await layout()).keep_ghost));
  await frames(3);
  await api('set_options_json', '{"method":"lm","scaling":"extremal"}');
  await api('run');
  await frames(3);
  assert.ok(JSON.parse(await api('report_json')).iterations > 0);
  await renderedStats(page, 'browser-ghost-comparison.png');
  // The iteration scrubber goes back to iteration 1 and forward again.
  const last = (await report()).iterations;
  const sb = (await layout()).scrubber;
  await page.mouse.click(sb.x + 4, sb.y + sb.h / 2);
  await frames(3);
  assert.equal((await report()).iterations, 0, 'the scrubber went back to the start');
  await page.mouse.click(sb.x + 96, sb.y + sb.h / 2);
  await frames(3);
  assert.ok((await report()).iterations > 0 && (await report()).iterations <= last);
  // Jacobian columns, the spectrum under each scaling, the parameter trajectories.
  await page.mouse.click(...centre((await layout()).view_menu));
  await frames(3);
  await page.mouse.click(...centre((await layout()).jacobian_toggle));
  await frames(3);
  // Closed by a click on the menu bar's caption (Escape would close the
  // lesson when no menu is open, and with it the lesson's own session).
  await page.mouse.click(page.viewportSize().width - 10, 12);
  await frames(3);
  await page.mouse.click(...centre((await layout()).sv_view_1));
  await frames(3);
  await page.mouse.click(...centre((await layout()).convergence_view_1));
  await frames(4);
  const lj = await layout();
  assert.ok(lj.jacobian_legend, 'the Jacobian arrows and their legend are drawn');
  assert.ok(lj.singular_values_by_scaling, 'the spectrum under each scaling is shown');
  await renderedStats(page, 'browser-jacobian-scalings.png');
  // The light theme and a UI zoom from the View menu are remembered across a reload.
  await page.setViewportSize({ width: 1280, height: 800 });
  await frames(3);
  await page.mouse.click(...centre((await layout()).view_menu));
  await frames(3);
  await page.mouse.click(...centre((await layout()).dark_theme));
  await frames(3);
  // The menu closes on a click: open it again for the zoom.
  await page.mouse.click(...centre((await layout()).view_menu));
  await frames(3);
  await page.mouse.click(...centre((await layout()).zoom_in));
  await frames(4);
  const chosen = JSON.parse(await api('settings_json'));
  assert.equal(chosen.dark, false);
  assert.ok(chosen.zoom > 1.05, JSON.stringify(chosen));
  await page.reload({ waitUntil: 'load' });
  await page.waitForFunction(() => window.fingercalReady || window.fingercalError, null, { timeout: 90_000 });
  await frames(4);
  assert.deepEqual(JSON.parse(await api('settings_json')), chosen);
  await renderedStats(page, 'browser-light-zoomed.png');
  assert.deepEqual(errors, []);
  await page.close();
  // A bad value in a link: a message, the default kept, never a blank page.
  const second = await openApp('#method=newton&iter=2');
  await second.frames(4);
  assert.match(await second.api('error_message'), /method=newton/);
  const r2 = await second.report();
  assert.equal(r2.method, 'lm');
  assert.equal(r2.iterations, 2);
  assert.deepEqual(second.errors, []);
  await second.page.close();
});

// A browser without WebAssembly SIMD gets a plain sentence, not a CompileError;
// the licences of the bundled fonts are served next to it.
test('a browser without wasm SIMD is told so, and the font licences are served', async () => {
  const page = await browser.newPage({ viewport: { width: 1024, height: 600 } });
  await page.addInitScript(() => {
    const validate = WebAssembly.validate;
    // Refuse exactly the page's probe: a module with a v128 result type.
    WebAssembly.validate = (bytes) => (bytes.length < 64 && bytes.includes(0x7b) ? false : validate(bytes));
  });
  await page.goto(base + '/', { waitUntil: 'load' });
  await page.waitForFunction(() => window.fingercalError, null, { timeout: 30_000 });
  const status = await page.evaluate(() => document.getElementById('status').textContent);
  assert.match(status, /lacks WebAssembly SIMD \(Chrome 91, Firefox 89 or Safari 16\.4/);
  for (const f of ['UFL.txt', 'Hack-LICENSE.txt']) {
    const r = await page.request.get(`${base}/${f}`);
    assert.equal(r.status(), 200, f);
    assert.match(await r.text(), f === 'UFL.txt' ? /UBUNTU FONT LICENCE/ : /MIT License/);
  }
  await page.close();
});

// The download a user waits for: the bundle as served, gzipped at the
// highest level, within the budget of issue 7 (2.4 MB).
test('the wasm bundle stays within its size budget', () => {
  const wasm = fs.readFileSync(path.join(dist, 'fingercal_bg.wasm'));
  const gz = zlib.gzipSync(wasm, { level: 9 }).length;
  console.log(`bundle: ${(wasm.length / 1e6).toFixed(2)} MB raw, ${(gz / 1e6).toFixed(2)} MB gzipped`);
  // 2.33 MB when the budget was set; 2.48 MB once the alignment view brought
  // the lab readers (C3D through c3dio, TRC, TSV/CSV, glove logs) into the app;
  // 2.57 MB with our own C3D walk; 2.63 MB with coupled sensors and the
  // lesson's questions. Issue 27 lets the teaching work take it to 3.0 MB.
  assert.ok(gz <= 3.0e6, `${(gz / 1e6).toFixed(2)} MB gzipped is over 3.0 MB (built without wasm-opt? \`cargo xtask test\` runs it)`);
});

// WebGPU where the browser offers it: SwiftShader's Vulkan gives headless
// Chromium a WebGPU adapter with these flags (see docs/DESIGN.md §7).
test('the app draws through WebGPU when the browser has an adapter', async () => {
  const gpu = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--disable-quic', '--enable-unsafe-webgpu', '--enable-features=Vulkan',
      '--use-vulkan=swiftshader', '--use-angle=swiftshader'],
  });
  try {
    const page = await gpu.newPage({ viewport: { width: 1280, height: 800 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(base + '/', { waitUntil: 'load' });
    await page.waitForFunction(() => window.fingercalReady || window.fingercalError, null, { timeout: 90_000 });
    assert.equal(await page.evaluate(() => window.fingercalError ?? null), null);
    assert.equal(await page.evaluate(() => window.fingercal.backend()), 'webgpu');
    assert.equal(await page.evaluate(() => window.fingercal.step()), true);
    const st = await renderedStats(page, 'browser-webgpu.png');
    console.log(`webgpu screenshot: ${JSON.stringify(st)}`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page? ${JSON.stringify(st)}`);
    assert.deepEqual(errors, []);
  } finally {
    await gpu.close();
  }
});

// From the lab: a marker CSV (metres, the fingertip among other markers, a
// few hidden frames) at 100 Hz and a glove log at 50 Hz starting 0.37 s
// later on its own clock, made here from a simulated trial; dropped on the
// canvas together, then opened with *Open lab recordings…*; the alignment
// view used at four sizes; then the trial calibrates.
function labFiles(trialCsv) {
  const lines = trialCsv.split('\n').filter((l) => l && !l.startsWith('#'));
  const header = lines[0].split(',');
  const inputs = header.slice(1, -3);
  const rows = lines.slice(1).map((l) => l.split(',').map(Number));
  let markers = '# units: m\nTime,WRIST X,WRIST Y,WRIST Z,FINGERTIP X,FINGERTIP Y,FINGERTIP Z\n';
  rows.forEach((r, f) => {
    const hidden = (f >= 500 && f < 505) || f === 1200;
    const tip = hidden ? ',,' : r.slice(-3).map((v) => (v / 1000).toFixed(7)).join(',');
    markers += `${r[0].toFixed(4)},0.01,0.02,0.03,${tip}\n`;
  });
  let glove = `time,${inputs.join(',')}\n`;
  rows.forEach((r, f) => {
    if (f % 2 === 0 && r[0] >= 0.37) glove += `${(r[0] - 0.37).toFixed(4)},${r.slice(1, 1 + inputs.length).join(',')}\n`;
  });
  return { markers, glove };
}

// Files ([name, text]) dropped on the canvas together, as a user drops them.

test('lab recordings: dropped or opened, aligned, shown and calibrated', async () => {
  const { page, errors, api, frames, until, layout, centre, report } = await openApp();
  await frames(3);
  await api('simulate_json', '{"poses": 2400, "rate_hz": 100, "cycles": 6, "noise_angle": 0.01, "seed": 7}');
  const { markers, glove } = labFiles(await api('trial_csv'));
  await dropFiles(page, [['session.csv', markers], ['glove.csv', glove]]);
  await until('the import', () => JSON.parse(window.fingercal.lab_json()).report !== null);
  await until('the cost curve', () => JSON.parse(window.fingercal.lab_json()).cost_done);
  let lab = JSON.parse(await api('lab_json'));
  const r = lab.report;
  console.log(`lab drop: offset ${r.offset_s.toFixed(4)} s (confidence ${r.confidence?.toFixed(2)}), kept ${r.frames_kept} of ${r.marker_frames}, import ${lab.import_ms.toFixed(0)} ms`);
  assert.equal(lab.error, null);
  assert.deepEqual(lab.labels, ['WRIST', 'FINGERTIP']);
  assert.equal(r.marker_units, 'm');
  assert.ok(Math.abs(r.offset_s - 0.37) < 0.005, `offset ${r.offset_s}`);
  assert.equal(r.dropped_marker_gap, 6);
  assert.equal((await report()).poses, r.frames_kept);
  const best = lab.cost.reduce((a, b) => (b[1] < a[1] ? b : a));
  assert.ok(Math.abs(best[0] - 0.37) <= 0.013, `cost minimum at ${best[0]}`);

  // Open lab recordings… : the browser's file chooser, both files at once.
  const [chooser] = await Promise.all([
    page.waitForEvent('filechooser', { timeout: 10_000 }),
    page.mouse.click(...centre((await layout()).lab_open)),
  ]);
  assert.ok(chooser.isMultiple());
  await chooser.setFiles([
    { name: 'opened.csv', mimeType: 'text/csv', buffer: Buffer.from(markers) },
    { name: 'glove2.csv', mimeType: 'text/csv', buffer: Buffer.from(glove) },
  ]);
  // rfd's page dialog then asks for its Ok, as a user would click it.
  await page.getByRole('button', { name: 'Ok' }).click();
  await until('the opened pair', () => JSON.parse(window.fingercal.lab_json()).trial === 'opened.csv + glove2.csv')
    .catch(async (e) => { throw new Error(`${e.message}; lab: ${(await api('lab_json')).slice(0, 300)}`); });

  // The view at four sizes: drag the cost curve, scroll the window, look.
  for (const [w, h] of [[768, 1024], [1024, 600], [1280, 800], [1920, 1080]]) {
    await page.setViewportSize({ width: w, height: h });
    await frames(4);
    const l = await layout();
    assert.ok(l.lab_window && l.lab_window.w > 200, `the window at ${w}x${h}`);
    await page.mouse.move(...centre(l.lab_window));
    await page.mouse.wheel(0, 300);
    await frames(3);
    const c = (await layout()).lab_cost_plot;
    if (c && c.y + c.h < h) {
      await page.mouse.move(...centre(c));
      await page.mouse.down();
      await page.mouse.move(c.x + c.w * 0.3, c.y + c.h * 0.5, { steps: 5 });
      await page.mouse.up();
      await page.mouse.dblclick(...centre(c));
    }
    await frames(3);
    const st = await renderedStats(page, `browser-lab-${w}x${h}.png`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page at ${w}x${h}? ${JSON.stringify(st)}`);
  }
  // A file that is neither is refused by name; the trial stays.
  const bad = await page.evaluate(() => { try { window.fingercal.add_lab_file('notes.txt', new TextEncoder().encode('hello')); return null; } catch (e) { return String(e); } });
  assert.match(bad, /notes\.txt/);
  assert.equal(await api('run'), 'converged');
  const fit = await report();
  assert.ok(fit.rms_mm < 2, `rms ${fit.rms_mm}`);
  assert.deepEqual(errors, []);
  await page.close();
});

// A moving hand (README "From a moving hand"): the recording of
// assets/lab/ dropped with its glove log, the fingertip and the hand
// markers proposed from the labels; a hand marker unticked and ticked again
// by the mouse, Import pressed, the fit run: in the hand's frame it reaches
// the noise floor, where the tracker's frame missed by 100 mm.
test('a moving hand: dropped, hand markers picked, imported and fitted', async () => {
  const { page, errors, api, frames, until, layout, centre, report } = await openApp();
  await page.setViewportSize({ width: 1280, height: 800 });
  await frames(3);
  const read = (f) => fs.readFileSync(path.join(root, 'assets/lab', f), 'utf8');
  const [markers, glove] = [read('moving_hand.tsv'), read('moving_hand_glove.csv')];
  await dropFiles(page, [['moving_hand.tsv', markers], ['moving_hand_glove.csv', glove]]);
  await until('the import', () => JSON.parse(window.fingercal.lab_json()).report !== null);
  let lab = JSON.parse(await api('lab_json'));
  assert.equal(lab.marker, 'FINGERTIP');
  assert.deepEqual(lab.hand_markers, ['HAND_TOP', 'HAND_LEFT', 'HAND_RIGHT']);
  assert.equal(lab.proposed, true);
  // Untick HAND_TOP, and tick it again, by the mouse.
  await frames(3);
  const tick = async (label) => {
    const l = await layout();
    assert.ok(l[`lab_hand_${label}`], `the ${label} box is drawn`);
    await page.mouse.click(...centre(l[`lab_hand_${label}`]));
    await frames(3);
  };
  await tick('HAND_TOP');
  assert.deepEqual(JSON.parse(await api('lab_json')).hand_markers, ['HAND_LEFT', 'HAND_RIGHT']);
  await tick('HAND_TOP');
  assert.deepEqual(JSON.parse(await api('lab_json')).hand_markers, ['HAND_LEFT', 'HAND_RIGHT', 'HAND_TOP']);
  const t0 = Date.now();
  await page.mouse.click(...centre((await layout()).lab_import));
  await until('the import in the hand frame', () => JSON.parse(window.fingercal.lab_json()).proposed === false);
  lab = JSON.parse(await api('lab_json'));
  const r = lab.report;
  console.log(`moving hand: offset ${r.offset_s.toFixed(4)} s (confidence ${r.confidence.toFixed(2)}), hand travel ${r.hand.travel_mm.map((v) => v.toFixed(0)).join(' x ')} mm, residual ${r.hand.residual_rms_mm.toFixed(2)} mm, import ${lab.import_ms.toFixed(0)} ms (click to report ${Date.now() - t0} ms)`);
  assert.ok(Math.abs(r.offset_s - 0.43) < 0.005, `offset ${r.offset_s}`);
  assert.ok(r.hand.travel_mm[0] > 200);
  assert.equal(r.dropped_hand_gap, 10);
  assert.equal(await api('run'), 'converged');
  const fit = await report();
  assert.ok(fit.rms_mm < 2 && !fit.fit_quality.too_large, `rms ${fit.rms_mm}`);
  await frames(4);
  const l = await layout();
  assert.ok(l.lab_hand_residual, 'the residual plot is drawn');
  const st = await renderedStats(page, 'browser-moving-hand-1280x800.png');
  assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page? ${JSON.stringify(st)}`);
  assert.deepEqual(errors, []);
  await page.close();
});

// A 100 000-pose trial: hover frames cost about what they do at 500 poses
// (the plots draw each pixel column's min and max, the 3D view a decimated
// trace and at most 150 outliers), and an animated run spreads each
// iteration over three frames.
test('a 100 000-pose trial stays smooth', async () => {
  const { page, errors, api, frames } = await openApp();
  await frames(3);
  const hover = async () => {
    await api('reset_frame_stats');
    for (let i = 0; i < 30; i++) {
      await page.mouse.move(600 + 5 * i, 400 + (i % 3));
      await frames(1);
    }
    return JSON.parse(await api('frame_stats_json'));
  };
  const median = (values) => { const v = [...values].sort((a, b) => a - b); return v[Math.floor((v.length - 1) / 2)]; };
  const small = await hover();
  const t0 = Date.now();
  await api('simulate_json', '{"poses": 100000, "cycles": 200, "outliers": 0.006, "seed": 3}');
  const loadMs = Date.now() - t0;
  assert.equal(JSON.parse(await api('report_json')).poses, 100000);
  await frames(3);
  const big = await hover();
  const ratio = median(big.frames_ms) / median(small.frames_ms);
  console.log(`hover frames (ui ms): 500 poses median ${median(small.frames_ms).toFixed(2)}, 100 000 poses median ${median(big.frames_ms).toFixed(2)} (${ratio.toFixed(2)}x); whole-frame CPU ${median(small.frames_cpu_ms).toFixed(1)} vs ${median(big.frames_cpu_ms).toFixed(1)} ms; simulated and loaded in ${loadMs} ms`);
  assert.ok(ratio <= 3, `a hover frame at 100 000 poses takes ${ratio.toFixed(2)}x one at 500`);
  await api('reset_frame_stats');
  const t1 = Date.now();
  await api('run_animated');
  await page.waitForFunction(() => !JSON.parse(window.fingercal.frame_stats_json()).running, null, { timeout: 300_000, polling: 200 });
  const run = JSON.parse(await api('frame_stats_json'));
  const v = [...run.run_frames_ms].sort((a, b) => a - b);
  const fit = JSON.parse(await api('report_json'));
  console.log(`animated run of 100 000 poses: ${fit.iterations} iterations in ${Date.now() - t1} ms over ${v.length} frames; ui per frame median ${median(v).toFixed(1)} ms, max ${v.at(-1).toFixed(1)} ms; frames ${run.run_frames_ms.map((x) => Math.round(x)).join(" ")}`);
  assert.equal(fit.converged, true);
  assert.ok(v.length >= 3 * fit.iterations, `${v.length} frames for ${fit.iterations} iterations`);
  // The limit is on our own work in a frame; SwiftShader's drawing of the
  // canvas comes on top of it (hundreds of ms a frame on a 2-core machine).
  // Measured on the 2-core development machine: max 84-90 ms; the bound
  // leaves room for a loaded CI machine.
  assert.ok(median(v) <= 100 && v.at(-1) <= 150, `run frames: median ${median(v)} ms, max ${v.at(-1)} ms`);
  await renderedStats(page, 'browser-100k.png');
  assert.deepEqual(errors, []);
  await page.close();
});

// The lesson as a student walks it, then as a teacher checks it. In order,
// every step opens with its question: its text, its Try it and the views
// that would tell the answer wait (Next and the solver's keys locked) until
// the answer, clicked or typed, is committed; each Try it is pressed once;
// the self-check scores five of five. Then the steps in a random order by
// link, then Back through them all: each opens in the state it declares,
// the same however it was reached, and no step after the reduction ends
// rank deficient.
test('the lesson: asked before told, each step in its own state, however it is reached', async () => {
  const app = await openApp('#trial=trial2&method=gn&iter=3');
  const { page, errors, api, frames, until, layout, centre } = app;
  await frames(3);
  const lesson = async () => JSON.parse(await api('lesson_json'));
  const fingerprint = (l) => ({ now: l.now, identified: l.identified, stop: l.stop_reason });
  const steps = (await lesson()).steps;
  assert.equal(steps, 18);
  await page.mouse.click(...centre((await layout()).lesson_open));
  await until('step 1', () => JSON.parse(window.fingercal.lesson_json()).step === 1);
  const opened = {};
  for (let k = 1; k <= steps; k++) {
    await frames(2);
    const l = await lesson();
    assert.equal(l.step, k);
    assert.match(l.now, new RegExp(`lesson=${k}$`));
    // A state of the link's keys is the hash; one that sets a scene (a
    // simulation, raw sensors, a pose) comes back by lesson= alone.
    const linkKeys = ['trial', 'method', 'scaling', 'estimator', 'iter', 'sv'];
    if (l.state.split('&').every((p) => linkKeys.includes(p.split('=')[0]))) {
      assert.ok(l.now.startsWith(l.state), `step ${k} opened in ${l.now}, declared ${l.state}`);
    }
    opened[k] = fingerprint(l);
    const t0 = Date.now();
    const q = await answerLesson(app);
    console.log(`lesson step ${k}: ${q.replies.map((r) => `${r.id} ${r.answer} (${r.correct ? 'right' : r.truth})`).join('; ')} in ${Date.now() - t0} ms`);
    assert.ok(q.replies.every((r) => r.correct === true), `step ${k}: ${JSON.stringify(q.replies)}`);
    if (k === steps) assert.deepEqual(q.score, { right: 5, skipped: 0, asked: 5 }, 'the self-check scores');
    assert.deepEqual(fingerprint(await lesson()), opened[k], `step ${k}: answering kept the step's state`);
    if (k === steps) {
      assert.equal((await layout()).lesson_try, undefined, 'the self-check has no Try it');
      break;
    }
    const before = (await lesson()).now;
    const slider = (await layout()).lesson_slider;
    if (slider) {
      // A slider step: press on its handle and drag it to the left.
      const kappa = async () => JSON.parse(await api('analysis_json')).identified.condition_number;
      const [k0, r0] = [await kappa(), await api('report_json')];
      const l0 = await lesson();
      const handle = l0.state.includes('sim=') ? slider.x + 98 : slider.x + 50;
      await page.mouse.move(handle, slider.y + slider.h / 2);
      await page.mouse.down();
      await page.mouse.move(slider.x + 30, slider.y + slider.h / 2, { steps: 6 });
      await page.mouse.up();
      await frames(3);
      const k1 = await kappa();
      console.log(`lesson step ${k}: the slider moved κ ${k0.toFixed(2)} -> ${k1.toFixed(2)}`);
      assert.notEqual(await api('report_json'), r0, `step ${k}: the slider changed the problem`);
      if (l0.state.includes('sim=')) assert.ok(k1 > 1.2 * k0, `step ${k}: a shorter curl raises κ (${k0} -> ${k1})`);
    } else {
      await page.mouse.click(...centre((await layout()).lesson_try));
    }
    await frames(3);
    await until(`step ${k}'s Try it`, () => !JSON.parse(window.fingercal.frame_stats_json()).running);
    const after = await lesson();
    console.log(`lesson step ${k}: ${before} -> Try it -> ${after.now} (${after.identified.length} identified, ${after.stop_reason ?? 'not stopped'})`);
    if (k > 6) assert.ok(!/rank deficient/.test(after.stop_reason ?? ''), `step ${k}: ${after.stop_reason}`);
    if ((await lesson()).state.includes('method=gn')) {
      // Take one Gauss-Newton step: one more iteration each press.
      await page.mouse.click(...centre((await layout()).lesson_try));
      await frames(3);
      assert.equal(JSON.parse(await api('report_json')).iterations, 2, 'the second press takes the second iteration');
    }
    await page.mouse.click(...centre((await layout()).lesson_next));
    await until(`step ${k + 1}`, (n) => JSON.parse(window.fingercal.lesson_json()).step === n, k + 1);
  }
  for (const k of [7, 3, 10, 12, 1, 17, 11, 5, 18, 9, 2, 8, 4, 6, 14, 16, 13, 15]) {
    await page.evaluate((k) => { location.hash = `lesson=${k}`; }, k);
    await page.mouse.move(700 + k, 300);
    await until(`step ${k} by link`, (n) => JSON.parse(window.fingercal.lesson_json()).step === n, k);
    await frames(2);
    assert.deepEqual(fingerprint(await lesson()), opened[k], `step ${k} by link`);
    // A click inside the step, which the next step must not inherit.
    const t = (await layout()).lesson_try ?? (await layout()).lesson_slider;
    if (k < steps) await page.mouse.click(...centre(t));
    await frames(2);
  }
  await api('open_lesson', steps);
  for (let k = steps; k >= 1; k--) {
    await frames(2);
    assert.deepEqual(fingerprint(await lesson()), opened[k], `step ${k} by Back`);
    if (k > 1) {
      await page.mouse.click(...centre((await layout()).lesson_back));
      await until(`back to ${k - 1}`, (n) => JSON.parse(window.fingercal.lesson_json()).step === n, k - 1);
    }
  }
  await renderedStats(page, 'browser-lesson-walk.png');
  assert.deepEqual(errors, []);
  await page.close();
});
