// Class mode in headless Chromium (issue 27, part 4): a teacher writes a
// class link in its window, three students open it on pages of their own,
// join by name, answer differently, and export their records; the teacher
// drops the three files (one edited by hand) on the teacher view, whose
// tables must count what was answered, and exports its CSV.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { useApp, openApp, renderedStats, dropFiles } from './harness.mjs';

useApp();

const SET = ['glove-noise-rms', 'planar-zero-sv', 'never-moves'];

async function click(app, name) {
  await app.frames(2);
  const r = (await app.layout())[name];
  assert.ok(r && r.w > 0, `${name} is drawn`);
  await app.page.mouse.click(...app.centre(r));
  await app.frames(2);
}

// Scrolls the writer's exercise list until `name` is inside it.
async function intoList(app, name) {
  for (let i = 0; i < 30; i++) {
    const l = await app.layout();
    const r = l[name], box = l.class_set;
    if (r && box && r.y >= box.y && r.y + r.h <= box.y + box.h) return;
    await app.page.mouse.move(...app.centre(box));
    await app.page.mouse.wheel(0, r && r.y < box.y ? -60 : 60);
    await app.frames(2);
  }
  assert.fail(`${name} never came into the list`);
}

async function download(app, menuItem) {
  await click(app, 'class_menu');
  const [d] = await Promise.all([
    app.page.waitForEvent('download', { timeout: 10_000 }),
    click(app, menuItem),
  ]);
  return { name: d.suggestedFilename(), text: fs.readFileSync(await d.path(), 'utf8') };
}

test('class mode: a link written, three students, their records, the teacher view', async () => {
  // The teacher writes the link by mouse and keys.
  const teacher = await openApp();
  const list = JSON.parse(await teacher.api('exercises_json'));
  await click(teacher, 'class_menu');
  await click(teacher, 'class_write');
  await click(teacher, 'class_code');
  await teacher.page.keyboard.type('ROB-101');
  await click(teacher, 'class_due');
  await teacher.page.keyboard.type('2099-01-15');
  await click(teacher, 'class_first');
  for (const id of SET) {
    const name = `class_pick_${list.findIndex((e) => e.id === id) + 1}`;
    await intoList(teacher, name);
    await click(teacher, name);
  }
  await click(teacher, 'class_try');
  await renderedStats(teacher.page, 'browser-class-link.png');
  const hash = await teacher.api('class_link', JSON.stringify({ code: 'ROB-101', set: SET, due: '2099-01-15', first_counts: true }));
  assert.equal(JSON.parse(await teacher.api('class_json')).invite, 'ROB-101');
  assert.ok((await teacher.api('url_state')).endsWith(hash), `the page's hash carries the class: ${await teacher.api('url_state')}`);
  await click(teacher, 'class_later');
  assert.equal(JSON.parse(await teacher.api('class_json')).invite, null);

  // Three students, each on a page of their own, join by name.
  const names = ['Ada', 'Alan', 'Grace'];
  const students = [];
  for (const [k, name] of names.entries()) {
    const s = await openApp('#' + hash);
    await s.until('the join window', () => JSON.parse(window.fingercal.layout_json()).class_name);
    if (k === 0) await renderedStats(s.page, 'browser-class-join.png');
    await click(s, 'class_name');
    await s.page.keyboard.type(name);
    if (k === 0) await s.page.keyboard.press('Enter');
    else await click(s, 'class_join');
    await s.until('joined', () => JSON.parse(window.fingercal.class_json()).student !== null);
    const c = JSON.parse(await s.api('class_json'));
    assert.equal(c.student, name);
    assert.deepEqual(c.set, SET);
    assert.equal(JSON.parse(await s.api('exercise_json')).id, SET[0], 'the class opens at its first exercise');
    students.push(s);
  }
  const [ada, alan, grace] = students;

  // Neighbours get different numbers, each judged right on their own.
  const rms = [];
  for (const s of students) rms.push(JSON.parse(await s.api('solve_exercise', 'glove-noise-rms')));
  console.log(`glove-noise-rms: ${names.map((n, k) => `${n} ${rms[k].toFixed(3)} mm`).join(', ')}`);
  assert.equal(new Set(rms.map((x) => x.toFixed(6))).size, 3, `${rms}`);
  // Ada types hers into the panel and presses Enter.
  await ada.api('open_exercise', 'glove-noise-rms');
  await click(ada, 'exercise_number');
  await ada.page.keyboard.type(rms[0].toFixed(4));
  await ada.page.keyboard.press('Enter');
  await ada.until('Ada checked', () => JSON.parse(window.fingercal.exercise_json()).correct !== null);
  assert.equal(JSON.parse(await ada.api('exercise_json')).correct, true);
  const answer = async (s, id, a) => JSON.parse(await s.api('answer_exercise', id, a)).correct;
  assert.equal(await answer(alan, 'glove-noise-rms', '99'), false);
  assert.equal(await answer(alan, 'glove-noise-rms', String(rms[1])), true);
  assert.equal(await answer(grace, 'glove-noise-rms', String(rms[2])), true);

  // The rest: Ada right, Alan after a hint (clicked), Grace wrong; never-moves: Ada right, Alan wrong, Grace not at all.
  const solved = async (s, id) => s.api('solve_exercise', id);
  assert.equal(await answer(ada, 'planar-zero-sv', await solved(ada, 'planar-zero-sv')), true);
  await alan.api('open_exercise', 'planar-zero-sv');
  await click(alan, 'exercise_hint');
  assert.equal(JSON.parse(await alan.api('exercise_json')).hint_shown, true);
  assert.equal(await answer(alan, 'planar-zero-sv', await solved(alan, 'planar-zero-sv')), true);
  assert.equal(await answer(grace, 'planar-zero-sv', '2'), false);
  assert.equal(await answer(ada, 'never-moves', await solved(ada, 'never-moves')), true);
  assert.equal(await answer(alan, 'never-moves', '["theta0"]'), false);
  const scores = [];
  for (const s of students) scores.push(JSON.parse(await s.api('class_json')).score);
  assert.deepEqual(scores, [3, 1, 1], 'first answer counts: Alan was wrong first on the RMS');

  // Each exports their record from the Class menu.
  const files = [];
  for (const s of students) files.push(await download(s, 'class_export'));
  assert.deepEqual(files.map((f) => f.name), ['ROB-101-ada.json', 'ROB-101-alan.json', 'ROB-101-grace.json']);
  const edited = files[2].text.replace('"score": 1', '"score": 3');
  assert.notEqual(edited, files[2].text, 'Grace raises her own score by hand');

  // The teacher opens the view from the menu and drops the three files.
  await click(teacher, 'class_menu');
  await click(teacher, 'teacher_open');
  await dropFiles(teacher.page, [[files[0].name, files[0].text], [files[1].name, files[1].text], [files[2].name, edited]]);
  await teacher.until('three records', () => JSON.parse(window.fingercal.teacher_json()).students.length === 3);
  const view = JSON.parse(await teacher.api('teacher_json'));
  assert.deepEqual(view.errors, []);
  assert.deepEqual(view.students.map((s) => [s.student, s.score]), [['Ada', 3], ['Alan', 1], ['Grace', 1]]);
  assert.deepEqual(view.students.map((s) => s.flags.some((f) => f.startsWith('edited'))), [false, false, true]);
  const row = (id) => view.exercises.find((e) => e.id === id);
  assert.deepEqual(view.exercises.map((e) => e.id), SET);
  assert.deepEqual([row('glove-noise-rms').answered, row('glove-noise-rms').first_try_right], [3, 2]);
  assert.deepEqual(row('glove-noise-rms').wrong_answers, [['99', 1]]);
  assert.deepEqual([row('planar-zero-sv').answered, row('planar-zero-sv').first_try_right, row('planar-zero-sv').hinted], [3, 2, 1]);
  assert.deepEqual(row('planar-zero-sv').wrong_answers, [['2', 1]]);
  assert.deepEqual([row('never-moves').answered, row('never-moves').first_try_right], [2, 1]);
  assert.deepEqual(row('never-moves').wrong_answers, [['theta0', 1]]);

  // Its CSV: one row per student and exercise.
  const [d] = await Promise.all([
    teacher.page.waitForEvent('download', { timeout: 10_000 }),
    click(teacher, 'teacher_csv'),
  ]);
  assert.equal(d.suggestedFilename(), 'fingercal-class.csv');
  const csv = fs.readFileSync(await d.path(), 'utf8');
  assert.equal(csv, await teacher.api('teacher_csv'));
  assert.equal(csv.trim().split('\n').length, 1 + 3 * SET.length);

  // The view at four sizes: scroll it, look.
  for (const [w, h] of [[768, 1024], [1024, 600], [1280, 800], [1920, 1080]]) {
    await teacher.page.setViewportSize({ width: w, height: h });
    await teacher.frames(4);
    const l = await teacher.layout();
    assert.ok(l.teacher_window && l.teacher_window.w > 200, `the teacher view at ${w}x${h}`);
    await teacher.page.mouse.move(...teacher.centre(l.teacher_window));
    await teacher.page.mouse.wheel(0, 200);
    await teacher.frames(3);
    const st = await renderedStats(teacher.page, `browser-teacher-${w}x${h}.png`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page at ${w}x${h}? ${JSON.stringify(st)}`);
  }
  for (const app of [teacher, ...students]) assert.deepEqual(app.errors, []);
});
