// Boot: load the wasm core, then run the scripted controller episode by episode, a slice of
// steps per animation frame so the page stays responsive. No physics or control logic here.
import init, { WalkerEnv, HeuristicController } from './pkg/walker_lab.js';

const START_X = 4.6481; // hull origin x at reset (src/env/bipedal_walker.rs, SPAWN)
const STEPS_PER_FRAME = 200;

const $ = (id) => document.getElementById(id);

function readInt(id, min, max) {
  const text = $(id).value.trim();
  const value = Number(text);
  if (text === '' || !Number.isInteger(value) || value < min || value > max) {
    throw new Error(`${id} must be a whole number from ${min} to ${max}`);
  }
  return value;
}

function addRow(cells) {
  const tr = document.createElement('tr');
  for (const c of cells) {
    const td = document.createElement('td');
    td.textContent = c;
    tr.appendChild(td);
  }
  $('results').querySelector('tbody').appendChild(tr);
}

function runEpisode(env, controller, seed) {
  return new Promise((resolve) => {
    let obs = env.reset(seed);
    controller.reset();
    let ret = 0;
    const frame = () => {
      for (let i = 0; i < STEPS_PER_FRAME; i++) {
        const step = env.step(controller.act(obs));
        ret += step.reward;
        obs = step.obs;
        if (step.terminated || step.truncated) {
          const fell = step.terminated && step.reward === -100;
          const outcome = fell ? 'fell' : step.terminated ? 'finished' : 'time limit';
          resolve({ seed, distance: env.hullX - START_X, ret, steps: env.steps, outcome });
          return;
        }
      }
      requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);
  });
}

async function run(event) {
  event.preventDefault();
  $('error').textContent = '';
  let seed, episodes;
  try {
    seed = readInt('seed', 0, 2 ** 31);
    episodes = readInt('episodes', 1, 1000);
  } catch (e) {
    $('error').textContent = e.message;
    return;
  }
  $('run').disabled = true;
  $('results').querySelector('tbody').replaceChildren();
  const env = new WalkerEnv($('hardcore').checked);
  const controller = new HeuristicController(!$('published').checked);
  for (let k = 0; k < episodes; k++) {
    $('status').textContent = `Running episode ${k + 1} of ${episodes}…`;
    const r = await runEpisode(env, controller, seed + k);
    addRow([r.seed, r.distance.toFixed(2), r.ret.toFixed(2), r.steps, r.outcome]);
  }
  $('status').textContent = `Done: ${episodes} episode(s).`;
  $('run').disabled = false;
  env.free();
  controller.free();
}

await init();
$('status').textContent = 'Ready.';
$('controls').addEventListener('submit', run);
$('run').click();
