// Differential test against the official RCJ Rescue CMS's own code (robocup-junior/rcj-rescue-cms, MIT, vendored
// unchanged in helper/; config/ and models/ are stand-ins for its logger and database). For every map — each
// built-in course and generated courses as `arena course export` writes them, and variants of each (a checkpoint
// on the start tile, one on the exit tile, many victims, tile types listed in another order) — the CMS's
// pathFinder.js must find the path our export wrote, and for random run records built from the CMS's own
// initRunData.js, `arena course score` must give exactly the score of its scoreCalculatorRules/2025.js. Records
// the CMS cannot score (its formula gives NaN) must be refused. Maps also round-trip: import → export → import.
//
// Run: ARENA_BIN=target/release/arena node --test tests/cms-official/ (part of `cargo xtask test`).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { createRequire } from 'node:module';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, readdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';

const require = createRequire(import.meta.url);
const { findPath } = require('./helper/pathFinder.js');
const { initLine } = require('./helper/initRunData.js');
const { calculateLineScore } = require('./helper/scoreCalculatorRules/2025.js');
const database = require('./models/lineMap.js');

const repo = fileURLToPath(new URL('../../', import.meta.url));
const arenaBin = process.env.ARENA_BIN ?? join(repo, 'target/release/arena');
const tileTypes = JSON.parse(readFileSync(join(repo, 'assets/tiles/cms/tile-types.json'), 'utf8'));
const SIDES = ['top', 'right', 'bottom', 'left'];
const EXIT = '58cfd6549792e9313b1610e0';
const work = mkdtempSync(join(tmpdir(), 'arena-cms-'));

function arena(...args) {
  const result = spawnSync(arenaBin, args, { encoding: 'utf8' });
  if (result.error) throw new Error(`cannot run ${arenaBin}: ${result.error.message} (build it: cargo build --release -p arena-cli)`);
  return result;
}

function arenaOk(...args) {
  const result = arena(...args);
  assert.equal(result.status, 0, `arena ${args.join(' ')}: ${result.stderr}`);
  return result.stdout;
}

// A seeded random number generator (mulberry32), so every run of the test checks the same records.
function random(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
const pick = (rng, list) => list[Math.floor(rng() * list.length)];

// The map as the CMS's database holds it: tiles a list, each tile type its own (looked up by id, as the CMS's
// upload keeps only the id), its `paths` in the schema's order (mongoose builds the object that way).
function asStored(exported) {
  const tiles = Object.entries(exported.tiles).map(([key, tile]) => {
    const [x, y, z] = key.split(',').map(Number);
    const id = typeof tile.tileType === 'object' ? tile.tileType._id : tile.tileType;
    const type = tileTypes.find((t) => t._id === id);
    assert.ok(type, `tile type ${id} of ${key} is not in the CMS's tile set`);
    const paths = {};
    for (const side of SIDES) if (type.paths?.[side]) paths[side] = type.paths[side];
    return {
      x, y, z,
      tileType: { ...type, paths },
      rot: tile.rot,
      items: { obstacles: tile.items.obstacles, speedbumps: tile.items.speedbumps, rampPoints: !!tile.items.rampPoints },
      levelUp: tile.levelUp,
      levelDown: tile.levelDown,
      checkPoint: !!tile.checkPoint,
    };
  });
  return {
    name: exported.name,
    startTile: { ...exported.startTile },
    startTile2: { ...exported.startTile2 },
    victims: { ...exported.victims },
    EvacuationAreaLoPIndex: 0,
    tiles,
  };
}

// Every built-in course and a few generated ones, as `arena course export` writes them.
function baseMaps() {
  const maps = [];
  for (const file of readdirSync(join(repo, 'assets/courses')).sort()) {
    const path = join(repo, 'assets/courses', file);
    if (file.startsWith('cms-')) {
      maps.push({ name: file, exported: JSON.parse(readFileSync(path, 'utf8')) });
      continue;
    }
    maps.push({ name: file, exported: JSON.parse(arenaOk('course', 'export', path)) });
  }
  for (const [seed, tiles, difficulty] of [[1, 12, 1], [2, 18, 3], [3, 24, 5], [4, 30, 4], [5, 40, 5], [6, 8, 2]]) {
    const course = join(work, `generated-${seed}.json`);
    arenaOk('course', 'generate', '--seed', String(seed), '--tiles', String(tiles), '--difficulty', String(difficulty),
      '--out', course);
    maps.push({ name: `generated seed ${seed}`, exported: JSON.parse(arenaOk('course', 'export', course)) });
  }
  // A start tile with a line on both sides: the CMS takes the last of its tile type's paths in the schema's order
  // (top, right, bottom, left) that leads to a tile, here the one from the left, so the robot drives right.
  const straight = (x) => ({
    x, y: 0, z: 0, rot: 0,
    tileType: { _id: '570c27c3f5a9dabe23f3af90', image: 'tile-0.png', paths: { left: 'right', right: 'left' } },
    items: { obstacles: 0, speedbumps: 0, rampPoints: false },
    checkPoint: false,
  });
  const between = {
    name: 'start between two tiles', width: 4, length: 1, height: 1, duration: 480, finished: true,
    startTile: { x: 1, y: 0, z: 0 }, startTile2: { x: -1, y: -1, z: -1 }, victims: { live: 0, dead: 0 },
    tiles: {
      '0,0,0': straight(0), '1,0,0': straight(1), '2,0,0': straight(2),
      '3,0,0': { ...straight(3), rot: 90, tileType: { _id: EXIT, image: 'exit.png', paths: { bottom: 'top' } } },
    },
  };
  const betweenFile = join(work, 'between.json');
  writeFileSync(betweenFile, JSON.stringify(between));
  const betweenCourse = join(work, 'between.course.json');
  writeFileSync(betweenCourse, arenaOk('course', 'import', betweenFile));
  maps.push({ name: between.name, exported: JSON.parse(arenaOk('course', 'export', betweenCourse)) });
  return maps;
}

// The variants of a map that the CMS treats in its own way.
function variants(base) {
  const out = [{ name: base.name, exported: base.exported }];
  const copy = () => structuredClone(base.exported);
  const keyOf = (c) => `${c.x},${c.y},${c.z}`;
  const start = copy();
  start.tiles[keyOf(start.startTile)].checkPoint = true;
  out.push({ name: `${base.name}, start tile a checkpoint`, exported: start });
  const exit = copy();
  const exitKey = Object.keys(exit.tiles).find((k) => {
    const type = exit.tiles[k].tileType;
    return (typeof type === 'object' ? type._id : type) === EXIT;
  });
  if (exitKey) {
    exit.tiles[exitKey].checkPoint = true;
    out.push({ name: `${base.name}, exit tile a checkpoint`, exported: exit });
  }
  const many = copy();
  many.victims = { live: 9, dead: 6 };
  out.push({ name: `${base.name}, 9 live and 6 dead victims`, exported: many });
  const reordered = copy();
  for (const tile of Object.values(reordered.tiles)) {
    if (typeof tile.tileType === 'object' && tile.tileType.paths) {
      tile.tileType.paths = Object.fromEntries(Object.entries(tile.tileType.paths).reverse());
    }
  }
  out.push({ name: `${base.name}, paths listed in reverse`, exported: reordered });
  return out;
}

function randomRecord(rng, initial) {
  const run = structuredClone(initial);
  for (const tile of run.tiles) for (const item of tile.scoredItems) item.scored = rng() < 0.65;
  run.LoPs = run.LoPs.map(() => pick(rng, [0, 0, 0, 1, 1, 2, 3, 4]));
  run.exitBonus = rng() < 0.5;
  run.showedUp = rng() < 0.8;
  const victims = pick(rng, [0, 1, 2, 3, 3, 4, 5, 7, 9, 12, 16]);
  run.rescueOrder = Array.from({ length: victims }, () => {
    const rescue = { victimType: pick(rng, ['LIVE', 'LIVE', 'DEAD', 'KIT']) };
    const zone = pick(rng, ['GREEN', 'GREEN', 'RED', undefined]);
    if (zone) rescue.zoneType = zone;
    return rescue;
  });
  return { tiles: run.tiles, LoPs: run.LoPs, exitBonus: run.exitBonus, showedUp: run.showedUp, rescueOrder: run.rescueOrder };
}

const maps = baseMaps().flatMap(variants);

test('the CMS path finder finds the path our export wrote, on every map and variant', () => {
  for (const map of maps) {
    const stored = asStored(map.exported);
    findPath(stored);
    const ours = map.exported.tiles;
    for (const tile of stored.tiles) {
      const mine = ours[`${tile.x},${tile.y},${tile.z}`];
      const where = `${map.name}, tile ${tile.x},${tile.y}`;
      // The variants change the map after our export wrote the path: only the base maps carry ours.
      if (!/, /.test(map.name)) {
        assert.deepEqual(mine.index ?? [], tile.index, `index of ${where}`);
        assert.deepEqual(mine.next ?? [], tile.next, `next of ${where}`);
        assert.deepEqual((mine.next_dir ?? []).map((d) => d ?? null), tile.next_dir.map((d) => d ?? null), `next_dir of ${where}`);
        assert.equal(mine.evacEntrance ?? -1, tile.evacEntrance ?? -1, `evacEntrance of ${where}`);
        assert.equal(mine.evacExit ?? -1, tile.evacExit ?? -1, `evacExit of ${where}`);
      }
    }
  }
});

test('arena course score equals the CMS 2025 formula on random records of every map', async () => {
  const rng = random(2025);
  let compared = 0;
  let refused = 0;
  let manyVictims = 0;
  let exitCheckpoints = 0;
  for (const [m, map] of maps.entries()) {
    const stored = asStored(map.exported);
    findPath(stored);
    database.useMap(stored);
    const initial = await initLine({ map: 'm', isNL: false }, '2025', false);
    const mapFile = join(work, `map-${m}.json`);
    writeFileSync(mapFile, JSON.stringify(map.exported));
    for (let r = 0; r < 6; r++) {
      const record = randomRecord(rng, initial);
      if (r === 4 && m % 3 === 0) {
        // More rescue kits than a double's multiplier holds: the CMS's score becomes Infinity (or NaN).
        record.rescueOrder = Array.from({ length: 95 + Math.floor(rng() * 12) }, () => ({ victimType: 'KIT' }));
      }
      if (r === 5) {
        // A record the CMS cannot score: a lack-of-progress count missing where the formula reads it.
        record.LoPs = record.LoPs.slice(0, Math.max(0, record.LoPs.length - 1 - Math.floor(rng() * 2)));
        record.exitBonus = true;
      }
      const official = calculateLineScore({ ...record, map: { victims: stored.victims, EvacuationAreaLoPIndex: stored.EvacuationAreaLoPIndex } });
      const runFile = join(work, `run-${m}-${r}.json`);
      writeFileSync(runFile, JSON.stringify(record));
      const result = arena('course', 'score', mapFile, runFile, '--json');
      const what = `${map.name}, record ${r} (${runFile})`;
      if (!Number.isFinite(official.score)) {
        assert.equal(result.status, 2, `${what}: the CMS gives ${official.score}, arena should refuse: ${result.stdout}`);
        assert.match(result.stderr, /LoPs\[\d+\]` is missing|overflows beyond 97/, what);
        refused++;
        continue;
      }
      assert.equal(result.status, 0, `${what}: ${result.stderr}`);
      const ours = JSON.parse(result.stdout);
      assert.equal(ours.breakdown.evacuation_lop_index, stored.EvacuationAreaLoPIndex, `EvacuationAreaLoPIndex of ${map.name}`);
      assert.equal(ours.raw_score, official.raw_score, `raw score of ${what}`);
      assert.equal(ours.multiplier, official.multiplier, `multiplier of ${what}`);
      assert.equal(ours.score, official.score, `score of ${what}`);
      compared++;
      if (ours.breakdown.victims.filter((v) => v.factor).length >= 7) manyVictims++;
      if (/exit tile a checkpoint/.test(map.name) && record.exitBonus) exitCheckpoints++;
    }
  }
  // The set must reach the cases that went wrong before: seven and more counted rescues, exits on checkpoints.
  console.log(`compared ${compared} records, ${manyVictims} with 7+ counted rescues, ${exitCheckpoints} exits on a checkpoint; refused ${refused}`);
  assert.ok(compared >= 200 && refused >= 20 && manyVictims >= 10 && exitCheckpoints >= 5,
    `compared ${compared}, refused ${refused}, many victims ${manyVictims}, exit checkpoints ${exitCheckpoints}`);
});

test('a map goes through import, export and import again unchanged', () => {
  for (const map of maps.filter((m) => !/, /.test(m.name))) {
    const file = join(work, `roundtrip-${map.name.replace(/\W+/g, '-')}.json`);
    writeFileSync(file, JSON.stringify(map.exported));
    const first = arenaOk('course', 'import', file);
    const courseFile = file.replace('.json', '.course.json');
    writeFileSync(courseFile, first);
    const again = arenaOk('course', 'export', courseFile);
    const againFile = file.replace('.json', '.again.json');
    writeFileSync(againFile, again);
    assert.equal(arenaOk('course', 'import', againFile), first, `${map.name}: the course changed on the way round`);
    const exported = JSON.parse(again);
    assert.equal(exported.name, map.exported.name, `${map.name}: the map's name`);
    assert.equal(exported.width, map.exported.width, `${map.name}: the map's width`);
    assert.equal(exported.length, map.exported.length, `${map.name}: the map's length`);
    assert.deepEqual(exported.victims, map.exported.victims, `${map.name}: victims`);
    assert.ok(exported.startTile2 && 'x' in exported.startTile2, `${map.name}: startTile2, which the CMS's upload reads`);
  }
});

test("the CMS's maximum score of a course without a zone counts no victims", async () => {
  // What the CMS's `GET /api/maps/line/:map/maxScore` computes: every item scored, every victim rescued, exit.
  const firstLine = maps.find((m) => m.name === 'rescue-first-line.json');
  assert.deepEqual(firstLine.exported.victims, { live: 0, dead: 0 });
  assert.deepEqual(firstLine.exported.startTile2, { x: -1, y: -1, z: -1 });
  const stored = asStored(firstLine.exported);
  findPath(stored);
  database.useMap(stored);
  const full = await initLine({ map: 'm', isNL: false, exitBonus: true }, '2025', true);
  assert.equal(calculateLineScore(full).score, 105);
});
