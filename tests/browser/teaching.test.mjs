// Exercise mode and touch in headless Chromium: every exercise answered
// right (with the engine's own answer) and wrong, through the JS API and
// through the panel's widgets; records kept across a reload; the keys; one
// finger rotating, two panning, a pinch zooming and a tap picking a pose.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { useApp, openApp, renderedStats, answerLesson, artifacts } from './harness.mjs';

useApp();

// The views right of the side panel (finger view and plots), as PNG bytes.
async function views(page, layout) {
  await page.waitForTimeout(300);
  const side = (await layout()).side_panel;
  const vp = page.viewportSize();
  const x = Math.ceil(side.x + side.w + 2);
  return page.screenshot({ clip: { x, y: 30, width: vp.width - x, height: vp.height - 30 } });
}

test('exercises: each answered right and wrong, by the API and by the panel', async () => {
  const { page, errors, api, frames, until, layout, centre } = await openApp();
  await frames(3);
  const list = JSON.parse(await api('exercises_json'));
  assert.ok(list.length >= 12, `${list.length} exercises`);
  const state = async () => JSON.parse(await api('exercise_json'));
  for (const [k, e] of list.entries()) {
    const t0 = Date.now();
    const right = await api('solve_exercise', e.id);
    await frames(3);
    const before = await views(page, layout);
    const t1 = Date.now();
    const got = JSON.parse(await api('answer_exercise', e.id, right));
    const checkMs = Date.now() - t1;
    assert.equal(got.correct, true, `${e.id}: the engine's answer ${right} was refused`);
    assert.match(got.reveal, /section|Table|Fig\./, `${e.id}: the reveal cites the paper`);
    await frames(3);
    const s = await state();
    assert.equal(s.revealed, true, e.id);
    assert.equal(s.number, k + 1);
    assert.match(s.now, new RegExp(`exercise=${k + 1}$`));
    const after = await views(page, layout);
    // Every reveal shows the truth in the views: its reveal_state, or the
    // Monte Carlo run the check leaves in the window.
    assert.ok(!before.equals(after), `${e.id}: the reveal left the views as they were`);
    if (k === 12) fs.writeFileSync(path.join(artifacts, `browser-exercise-${e.id}-revealed.png`), await page.screenshot());
    await api('open_exercise', e.id);
    // A wrong answer of the same kind: theta0 added to or taken from the
    // set, the next option, a number far off, five neighbouring poses, and
    // for a control the state it opens in (which fails by design).
    const set = e.kind === 'parameters' ? JSON.parse(right) : [];
    const wrong = {
      parameters: JSON.stringify(set.includes('theta0') ? set.filter((n) => n !== 'theta0') : [...set, 'theta0']),
      option: String((Number(right) + 1) % (e.options?.length ?? 1)),
      number: String(Number(right) * 3 + 10),
      poses: '[0,1,2,3,4]',
      control: 'null',
    }[e.kind];
    const no = JSON.parse(await api('answer_exercise', e.id, wrong));
    assert.equal(no.correct, false, `${e.id}: the wrong answer ${wrong} was accepted`);
    assert.equal((await state()).revealed, false, `${e.id}: a wrong answer revealed`);
    console.log(`exercise ${k + 1} ${e.id} (${e.kind}): right ${right}, wrong ${wrong}: ${got.answer} [check ${checkMs} ms, all ${Date.now() - t0} ms]`);
  }
  // Kept in local storage, and still there after a reload.
  const stored = JSON.parse(await page.evaluate(() => localStorage.getItem('fingercal.exercises')));
  assert.equal(Object.keys(stored).length, list.length);
  assert.ok(Object.values(stored).every((r) => r.correct && r.tries === 2 && r.tries_to_correct === 1));
  await page.reload({ waitUntil: 'load' });
  await page.waitForFunction(() => window.fingercalReady, null, { timeout: 90_000 });
  assert.equal(JSON.parse(await api('exercise_summary_json')).correct, list.length, 'the records outlive a reload');
  await page.evaluate(() => localStorage.removeItem('fingercal.exercises'));
  assert.deepEqual(errors, []);
  await page.close();
});

// Answers three exercises with the mouse and the keyboard at one size: an
// option clicked and checked, a number typed and entered, poses picked and
// added, parameters ticked; then the summary opens, Right and Escape move
// on and close, and the lesson is walked with the same keys.
async function walkPanel(size) {
  const app = await openApp();
  const { page, errors, api, frames, until, layout, centre } = app;
  await page.setViewportSize(size);
  await frames(5);
  const click = async (name) => {
    await frames(2);
    const r = (await layout())[name];
    assert.ok(r, `${name} is drawn at ${size.width}x${size.height}`);
    await page.mouse.click(...centre(r));
    await frames(3);
  };
  const state = async () => JSON.parse(await api('exercise_json'));
  await click('exercises_open');
  assert.equal((await state()).number, 1);
  // An option: arrow-theta0.
  const right = await api('solve_exercise', 'arrow-theta0');
  await click(`exercise_option_${right}`);
  await click('exercise_hint');
  assert.equal((await state()).hint_shown, true);
  await click('exercise_check');
  await until('arrow-theta0 revealed', () => JSON.parse(window.fingercal.exercise_json()).revealed);
  assert.equal((await state()).correct, true);
  await renderedStats(page, `browser-exercise-option-${size.width}x${size.height}.png`);
  // A number, typed: the RMS of glove noise alone.
  const rms = await api('solve_exercise', 'glove-noise-rms');
  await click('exercise_number');
  await page.keyboard.type(String(Number(rms).toFixed(1)));
  await page.keyboard.press('Enter');
  await until('glove-noise-rms checked', () => JSON.parse(window.fingercal.exercise_json()).correct !== null);
  assert.equal((await state()).correct, true, 'a typed 3.5 is within 25 % of the fit');
  // Poses: the engine's selection, picked one by one and added.
  const poses = JSON.parse(await api('solve_exercise', 'select-click'));
  for (const p of poses) {
    await api('select_pose', p);
    await click('exercise_add_pose');
  }
  await click('exercise_check');
  await until('select-click checked', () => JSON.parse(window.fingercal.exercise_json()).correct !== null);
  assert.equal((await state()).correct, true, `poses ${poses}`);
  await renderedStats(page, `browser-exercise-poses-${size.width}x${size.height}.png`);
  // Parameters, ticked: what can never move the fingertip.
  const never = JSON.parse(await api('solve_exercise', 'never-moves'));
  for (const name of never) await click(`exercise_parameter_${name}`);
  await page.keyboard.press('Enter');
  await until('never-moves checked', () => JSON.parse(window.fingercal.exercise_json()).correct !== null);
  assert.equal((await state()).correct, true, `ticked ${never}`);
  await click('exercise_summary');
  assert.ok((await layout()).exercise_summary_window, 'the summary opens');
  await renderedStats(page, `browser-exercise-summary-${size.width}x${size.height}.png`);
  const n = (await state()).number;
  await page.mouse.click(size.width - 20, size.height / 3);
  await page.keyboard.press('ArrowRight');
  await until('the next exercise', (n) => JSON.parse(window.fingercal.exercise_json())?.number === n + 1, n);
  await page.keyboard.press('Escape');
  await until('exercise mode closed', () => window.fingercal.exercise_json() === 'null');
  // The lesson takes the same keys. Its first question locks the way on;
  // once skipped, the arrows go on and back.
  await click('lesson_open');
  await renderedStats(page, `browser-lesson-question-${size.width}x${size.height}.png`);
  await page.mouse.click(size.width - 20, size.height / 3);
  await page.keyboard.press('ArrowRight');
  await frames(4);
  assert.equal(JSON.parse(await api('lesson_json')).step, 1, 'ArrowRight waits for the answer');
  await answerLesson(app, { skip: true });
  await page.mouse.click(size.width - 20, size.height / 3);
  await page.keyboard.press('ArrowRight');
  await until('lesson step 2 by the key', () => JSON.parse(window.fingercal.lesson_json()).step === 2);
  await page.keyboard.press('ArrowLeft');
  await until('lesson step 1 by the key', () => JSON.parse(window.fingercal.lesson_json()).step === 1);
  // A number typed and committed with Enter: the SVD step's question.
  await api('open_lesson', 5);
  await frames(3);
  const zero = JSON.parse(await api('solve_lesson_question'));
  await click('exercise_number');
  await page.keyboard.type(String(zero));
  await page.keyboard.press('Enter');
  await until('the SVD step answered', () => JSON.parse(window.fingercal.lesson_json()).questions.explanation_shown);
  assert.equal(JSON.parse(await api('lesson_json')).questions.replies[0].correct, true);
  await renderedStats(page, `browser-lesson-answered-${size.width}x${size.height}.png`);
  await page.mouse.click(size.width - 20, size.height / 3);
  await page.keyboard.press('Escape');
  await until('the lesson closed', () => JSON.parse(window.fingercal.lesson_json()).step === null);
  // Every standard error of the parameter table is whole in the side panel.
  await frames(3);
  const l = await layout();
  assert.ok(l.std_err_cells && l.std_err_cells.x + l.std_err_cells.w <= l.side_panel.x + l.side_panel.w - 8,
    `the std err column is cut at ${size.width}x${size.height}: ${JSON.stringify(l.std_err_cells)} in ${JSON.stringify(l.side_panel)}`);
  await page.evaluate(() => localStorage.removeItem('fingercal.exercises'));
  assert.deepEqual(errors, []);
  await page.close();
}

for (const size of [{ width: 768, height: 1024 }, { width: 1024, height: 600 }, { width: 1280, height: 800 }, { width: 1920, height: 1080 }]) {
  test(`the question panel by mouse and keyboard at ${size.width}x${size.height}`, () => walkPanel(size));
}

test('touch: one finger rotates, two pan, a pinch zooms, a tap picks a pose', async () => {
  const { page, errors, api, frames, layout, centre } = await openApp();
  await page.setViewportSize({ width: 768, height: 1024 });
  await frames(5);
  const cdp = await page.context().newCDPSession(page);
  const touch = async (type, points) => {
    await cdp.send('Input.dispatchTouchEvent', { type, touchPoints: points.map(([x, y], id) => ({ x, y, id })) });
    await frames(1);
  };
  const gesture = async (from, to, steps = 8) => {
    await touch('touchStart', from);
    for (let s = 1; s <= steps; s++) {
      await touch('touchMove', from.map(([x, y], i) => [x + (to[i][0] - x) * s / steps, y + (to[i][1] - y) * s / steps]));
    }
    await touch('touchEnd', []);
    await frames(3);
  };
  const camera = async () => JSON.parse(await api('camera_json'));
  // A tap on a drawn pose picks it.
  const before = Number(await api('selected_pose'));
  const [p, x, y] = (await camera()).poses.find(([p]) => p !== before && p > 0);
  await touch('touchStart', [[x, y]]);
  await touch('touchEnd', []);
  await frames(3);
  assert.equal(Number(await api('selected_pose')), p, `the tap at ${x}, ${y} picks pose ${p}`);
  const view = (await layout()).finger_view;
  const [cx, cy] = centre(view);
  let c0 = await camera();
  await gesture([[cx, cy]], [[cx + 80, cy + 30]]);
  let c1 = await camera();
  assert.ok(Math.abs(c1.yaw - c0.yaw) > 0.2, `one finger rotates: yaw ${c0.yaw} -> ${c1.yaw}`);
  assert.deepEqual(c1.target, c0.target, 'one finger does not pan');
  await gesture([[cx - 40, cy], [cx + 40, cy]], [[cx + 20, cy + 60], [cx + 100, cy + 60]]);
  const c2 = await camera();
  assert.ok(c2.target.some((v, i) => Math.abs(v - c1.target[i]) > 1), `two fingers pan: ${c1.target} -> ${c2.target}`);
  assert.ok(Math.abs(c2.yaw - c1.yaw) < 0.05, `two fingers do not rotate: ${c1.yaw} -> ${c2.yaw}`);
  await gesture([[cx - 30, cy], [cx + 30, cy]], [[cx - 120, cy], [cx + 120, cy]]);
  const c3 = await camera();
  assert.ok(c3.distance < 0.6 * c2.distance, `a pinch out zooms in: ${c2.distance} -> ${c3.distance}`);
  // In a plot, a pinch zooms (the plot's pixels change), and one or two fingers pan.
  const plot = (await layout()).errors;
  const clip = { x: plot.x, y: plot.y, width: plot.w, height: plot.h };
  const shot0 = await page.screenshot({ clip });
  const [px, py] = centre(plot);
  await gesture([[px - 20, py], [px + 20, py]], [[px - 60, py], [px + 60, py]]);
  const shot1 = await page.screenshot({ clip });
  assert.ok(!shot0.equals(shot1), 'a pinch zooms the plot');
  await gesture([[px, py]], [[px + 50, py]]);
  const shot2 = await page.screenshot({ clip });
  assert.ok(!shot1.equals(shot2), 'a drag pans the plot');
  await gesture([[px - 20, py], [px + 20, py]], [[px - 60, py + 20], [px - 20, py + 20]]);
  assert.ok(!shot2.equals(await page.screenshot({ clip })), 'two fingers pan the plot');
  await renderedStats(page, 'browser-touch-768x1024.png');
  assert.deepEqual(errors, []);
  await page.close();
});

// Issue 25: the teaching wing runs on a session of its own. A user's own
// trial, EIV, an excluded pose, a run and a ghost survive the whole lesson
// (each step's Try it pressed) and three exercises, and the banner switches.
async function usersWork(api) {
  await api('simulate_json', '{"poses": 300, "seed": 41, "cycles": 3}');
  await api('load_trial_csv', await api('trial_csv'));
  await api('set_options_json', '{"estimator": "eiv"}');
  await api('exclude_pose', 7, true);
  await api('run');
  await api('keep_ghost');
  return { url: await api('url_state'), report: await api('report_json'), ghost: await api('ghost_json') };
}

test('the lesson and three exercises leave the user\'s own work as it was', async () => {
  const app = await openApp();
  const { page, errors, api, frames, until, layout, centre } = app;
  const click = async (name) => {
    const r = (await layout())[name];
    assert.ok(r, `${name} is drawn`);
    await page.mouse.click(...centre(r));
  };
  await frames(3);
  const before = await usersWork(api);
  assert.notEqual(before.ghost, 'null');
  assert.match(before.report, /"estimator": "eiv"/);
  await click('lesson_open');
  await until('step 1', () => JSON.parse(window.fingercal.lesson_json()).step === 1);
  const steps = JSON.parse(await api('lesson_json')).steps;
  for (let k = 1; k <= steps; k++) {
    assert.ok((await layout()).teaching_banner, `step ${k}: the banner shows`);
    await answerLesson(app, { skip: true });
    // A slider step's Try it is its slider: a click on it moves it.
    if (k < steps) await click((await layout()).lesson_slider ? 'lesson_slider' : 'lesson_try');
    await frames(5);
    if (k < steps) {
      await click('lesson_next');
      await until(`step ${k + 1}`, (n) => JSON.parse(window.fingercal.lesson_json()).step === n, k + 1);
    }
  }
  await renderedStats(page, 'browser-teaching-banner-1280x800.png');
  // One click shows the user's work, one more the lesson again.
  await click('teaching_switch');
  await until('the user\'s session on screen', () => JSON.parse(window.fingercal.teaching_json()).on_screen === 'user');
  assert.equal(await api('url_state'), before.url);
  assert.equal(await api('report_json'), before.report);
  await click('teaching_switch');
  await until('the lesson again', () => JSON.parse(window.fingercal.teaching_json()).on_screen === 'teaching');
  assert.equal(JSON.parse(await api('lesson_json')).step, steps);
  // Three exercises, by the menu and Next, then closed by the menu.
  await click('exercises_open');
  await until('an exercise', () => window.fingercal.exercise_json() !== 'null');
  for (let i = 0; i < 2; i++) {
    const n = JSON.parse(await api('exercise_json')).number;
    await click('exercise_next');
    await until('the next exercise', (n) => JSON.parse(window.fingercal.exercise_json())?.number === n + 1, n);
  }
  await click('exercises_open');
  await until('the wing closed', () => !JSON.parse(window.fingercal.teaching_json()).open);
  await frames(3);
  assert.equal(await api('url_state'), before.url);
  assert.equal(await api('report_json'), before.report);
  assert.equal(await api('ghost_json'), before.ghost);
  assert.equal((await layout()).teaching_banner, undefined, 'no banner once closed');
  await page.evaluate(() => localStorage.removeItem('fingercal.exercises'));
  assert.deepEqual(errors, []);
  await page.close();
});

for (const size of [{ width: 768, height: 1024 }, { width: 1024, height: 600 }, { width: 1920, height: 1080 }]) {
  test(`the banner and its switch at ${size.width}x${size.height}`, async () => {
    const { page, errors, api, frames, until, layout, centre } = await openApp();
    await page.setViewportSize(size);
    await frames(3);
    const before = await usersWork(api);
    await api('open_lesson', 3);
    await frames(3);
    const banner = (await layout()).teaching_banner;
    assert.ok(banner && banner.x >= 0 && banner.x + banner.w <= size.width && banner.y + banner.h <= size.height, `${JSON.stringify(banner)}`);
    await renderedStats(page, `browser-teaching-banner-${size.width}x${size.height}.png`);
    await page.mouse.click(...centre((await layout()).teaching_switch));
    await until('the user\'s session', () => JSON.parse(window.fingercal.teaching_json()).on_screen === 'user');
    assert.equal(await api('url_state'), before.url);
    // The page's hash is the session on screen: with the lesson back, it says so.
    await page.mouse.click(...centre((await layout()).teaching_switch));
    await until('the lesson', () => JSON.parse(window.fingercal.teaching_json()).on_screen === 'teaching');
    await until('the hash', () => window.location.hash.includes('lesson=3'));
    await api('open_lesson', 0);
    await frames(3);
    assert.equal(await api('report_json'), before.report);
    assert.deepEqual(errors, []);
    await page.close();
  });
}
