// The preview page: a generic executor of the server's render plan
// (/api/plan: WGSL, every binding's bytes, the camera uniform's layout).
// It uploads the buffers, casts one stratum of every pixel a frame, adds
// the strata up and shows the running mean; orbit and zoom ask the server
// for the camera bytes (/api/view); parameter controls write the parameter
// buffer here, without a rebuild. Server-Sent Events (/api/events) say
// when a new build (or its diagnostics) is there.
'use strict';

const $ = (id) => document.getElementById(id);

// What tests and tools read (window.shadePreview).
const preview = {
  webgpu: false,
  adapter: '',
  status: null, // the server's last status
  generation: 0, // the generation of the plan being rendered
  samples: 0,
  total: 0,
  pipelines: 0, // ray caster pipelines made (one per new module)
  frameMs: 0,
  error: null, // the server's diagnostics text while the source does not build
  gpuError: null,
  view: { yaw: 0, pitch: 0, zoom: 1 },
  viewRequests: 0,
  viewApplied: 0,
  referenceProgress: [], // the last CPU reference's progress as seen: {render, done, total, running}
};
window.shadePreview = preview;
// Errors the page met (uncaught, or reported by the device), last 20.
preview.log = [];
function note(text) {
  preview.log.push(String(text));
  if (preview.log.length > 20) preview.log.shift();
}
window.addEventListener('error', (e) => note('error: ' + e.message));
window.addEventListener('unhandledrejection', (e) => note('unhandled: ' + (e.reason && e.reason.stack || e.reason)));

function fromB64(s) {
  const bin = atob(s);
  const u = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
  return u;
}

function toB64(u8) {
  let s = '';
  for (let i = 0; i < u8.length; i += 0x8000) s += String.fromCharCode.apply(null, u8.subarray(i, i + 0x8000));
  return btoa(s);
}

const key = (g, b) => g + '/' + b;

let device = null;
let context = null; // the canvas's 2D context
let R = null; // the renderer of the current plan
let busy = false;
let loading = false;
const overrides = new Map(); // "object/surface/name" -> value (kept across rebuilds)

const ACCUMULATE = `
struct A { count: u32, first: u32 }
@group(0) @binding(0) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> acc: array<vec4<f32>>;
@group(0) @binding(2) var<uniform> a: A;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
  let i = id.x;
  if i >= a.count { return; }
  if a.first == 1u { acc[i] = src[i]; } else { acc[i] = vec4<f32>(acc[i].xyz + src[i].xyz, acc[i].w); }
}`;

// The running mean to 8-bit sRGB (packed RGBA, the byte order of
// ImageData), drawn on a 2D canvas: a WebGPU canvas is not available in
// every browser that has WebGPU compute (headless Chromium on SwiftShader).
const DISPLAY = `
struct U { width: u32, height: u32, scale: f32, pad: u32 }
@group(0) @binding(0) var<storage, read> acc: array<vec4<f32>>;
@group(0) @binding(1) var<uniform> u: U;
@group(0) @binding(2) var<storage, read_write> px: array<u32>;
fn enc(x: f32) -> f32 {
  let c = clamp(x, 0.0, 1.0);
  return select(1.055 * pow(c, 1.0 / 2.4) - 0.055, 12.92 * c, c <= 0.0031308);
}
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
  let i = id.x;
  if i >= u.width * u.height { return; }
  let v = acc[i].xyz * u.scale;
  px[i] = pack4x8unorm(vec4<f32>(enc(v.x), enc(v.y), enc(v.z), 1.0));
}`;

function hud() {
  const s = preview.status;
  const parts = [];
  if (preview.adapter) parts.push(preview.adapter);
  if (R) parts.push(`${R.plan.width}x${R.plan.height}`, `samples ${preview.samples}/${preview.total}`,
    `${preview.frameMs.toFixed(1)} ms/frame`);
  if (s) parts.push(`generation ${s.generation}`, `compiles ${s.compiles}`);
  $('hud').textContent = parts.join(' · ');
}

function noWebGPU(why) {
  preview.webgpu = false;
  const el = $('nogpu');
  el.hidden = false;
  el.textContent = `No WebGPU here: ${why}. Showing the server's CPU renders instead ` +
    '(Chromium: enable WebGPU, or start it with --enable-unsafe-webgpu).';
  $('canvas').hidden = true;
}

async function cpuFallback() {
  const r = await fetch('/api/reference?' + viewQuery(), { method: 'POST' });
  const v = await r.json();
  if (v.png) {
    const img = $('fallback');
    img.src = 'data:image/png;base64,' + v.png;
    img.hidden = false;
  }
}

async function init() {
  if (!navigator.gpu) return noWebGPU('navigator.gpu is missing');
  let adapter = null;
  try {
    adapter = await navigator.gpu.requestAdapter();
  } catch (e) {
    return noWebGPU(String(e));
  }
  if (!adapter) return noWebGPU('navigator.gpu.requestAdapter() gave no adapter');
  const info = adapter.info || {};
  preview.adapter = [info.vendor, info.architecture, info.device, info.description].filter((x) => x).join(' ') ||
    'WebGPU adapter';
  const l = adapter.limits;
  // A scene binds at most four uniform buffers (every object's parameters
  // share one) and eight storage buffers, WebGPU's defaults, and a texture
  // per slot: ask for what the adapter has (as wgpu's side does).
  const requiredLimits = {};
  for (const name of ['maxUniformBuffersPerShaderStage', 'maxStorageBuffersPerShaderStage',
    'maxSampledTexturesPerShaderStage', 'maxBindingsPerBindGroup', 'maxStorageBufferBindingSize',
    'maxUniformBufferBindingSize', 'maxBufferSize']) {
    if (l[name] !== undefined) requiredLimits[name] = l[name];
  }
  device = await adapter.requestDevice({ requiredLimits });
  device.addEventListener('uncapturederror', (e) => note('WebGPU: ' + e.error.message));
  device.lost.then((e) => {
    preview.gpuError = `the WebGPU device was lost (${e.reason}): ${e.message}\n` + preview.log.join('\n');
    showGpuError(preview.gpuError);
  });
  preview.webgpu = true;
  context = $('canvas').getContext('2d');
  installOrbit();
  requestAnimationFrame(frame);
}

function showGpuError(text) {
  const el = $('gpuerror');
  el.hidden = !text;
  el.querySelector('pre').textContent = text || '';
}

function showStatus(s) {
  preview.status = s;
  preview.error = s.ok ? null : s.error.text;
  const el = $('errors');
  el.hidden = s.ok;
  if (!s.ok) {
    $('diagnostics').textContent = s.error.text;
    const ul = $('locations');
    ul.textContent = '';
    for (const d of s.error.diagnostics) {
      const li = document.createElement('li');
      if (d.file) {
        const a = document.createElement('a');
        a.href = '#';
        a.textContent = `${d.file}:${d.line}:${d.column}`;
        a.onclick = (ev) => { ev.preventDefault(); showSource(d.file, d.line); };
        li.append(a, ' ' + d.message);
      } else {
        li.textContent = d.message;
      }
      ul.append(li);
    }
  }
  hud();
}

// The source around a diagnostic's line (from the files the server lists).
async function showSource(file, line) {
  const files = (preview.status && preview.status.files) || [];
  const hit = files.find((f) => f === file || f.endsWith('/' + file));
  const pre = $('diagnostics');
  if (!hit || !preview.status) return;
  const root = commonRoot(files);
  const r = await fetch('/files/' + hit.slice(root.length).split('/').map(encodeURIComponent).join('/'));
  if (!r.ok) return;
  const lines = (await r.text()).split('\n');
  const from = Math.max(0, line - 4);
  pre.textContent = preview.error + '\n' + lines.slice(from, line + 3)
    .map((t, k) => `${String(from + k + 1).padStart(4)}${from + k + 1 === line ? ' >' : '  '} ${t}`).join('\n');
}

function commonRoot(files) {
  if (!files.length) return '';
  let p = files[0].slice(0, files[0].lastIndexOf('/') + 1);
  while (!files.every((f) => f.startsWith(p)) && p.length) p = p.slice(0, p.slice(0, -1).lastIndexOf('/') + 1);
  return p;
}

function connect() {
  const es = new EventSource('/api/events');
  es.onmessage = (ev) => {
    const s = JSON.parse(ev.data);
    showStatus(s);
    if (!preview.webgpu) {
      if (s.ok) cpuFallback();
      return;
    }
    if (s.ok && s.good_generation > preview.generation) loadPlan();
  };
}

async function loadPlan() {
  if (loading) return;
  loading = true;
  try {
    await loadPlanOnce();
  } catch (e) {
    preview.gpuError = String(e && e.stack || e);
    showGpuError(preview.gpuError);
  } finally {
    loading = false;
  }
  // A build that arrived meanwhile.
  const s = preview.status;
  if (s && s.ok && s.good_generation > preview.generation) loadPlan();
}

async function loadPlanOnce() {
  const r = await fetch('/api/plan');
  if (!r.ok) return;
  const { generation, plan } = await r.json();
  if (generation <= preview.generation) return;
  const count = (kind) => plan.bindings.filter((b) => b.kind === kind).length;
  const lim = device.limits;
  const over = [['uniform', count('uniform'), lim.maxUniformBuffersPerShaderStage],
    ['storage', count('storage') + count('output'), lim.maxStorageBuffersPerShaderStage],
    ['texture', count('texture'), lim.maxSampledTexturesPerShaderStage]].filter(([, n, m]) => n > m);
  if (over.length) {
    preview.gpuError = 'this adapter cannot bind the scene: ' +
      over.map(([k, n, m]) => `${n} ${k} bindings, at most ${m}`).join('; ') +
      ' (`shadec render --gpu` or the CPU reference can render it)';
    showGpuError(preview.gpuError);
    return;
  }
  device.pushErrorScope('validation');
  const module = device.createShaderModule({ code: plan.wgsl });
  const info = await module.getCompilationInfo();
  const errs = info.messages.filter((m) => m.type === 'error');
  if (errs.length) {
    await device.popErrorScope();
    preview.gpuError = 'WebGPU rejects the module:\n' +
      errs.map((m) => `${m.lineNum}:${m.linePos}: ${m.message}`).join('\n');
    showGpuError(preview.gpuError);
    return;
  }
  const U = GPUBufferUsage;
  const layouts = [[], [], [], []];
  const entries = [[], [], [], []];
  const buffers = new Map();
  let output = null;
  for (const b of plan.bindings) {
    const layout = { binding: b.binding, visibility: GPUShaderStage.COMPUTE };
    let resource;
    if (b.kind === 'uniform' || b.kind === 'storage') {
      const data = fromB64(b.data);
      const buf = device.createBuffer({
        size: Math.max(16, data.length),
        usage: (b.kind === 'uniform' ? U.UNIFORM : U.STORAGE) | U.COPY_DST,
      });
      device.queue.writeBuffer(buf, 0, data);
      buffers.set(key(b.group, b.binding), { buf, data });
      layout.buffer = { type: b.kind === 'uniform' ? 'uniform' : 'read-only-storage' };
      resource = { buffer: buf };
    } else if (b.kind === 'texture') {
      const l0 = b.levels[0];
      const tex = device.createTexture({
        size: [l0.width, l0.height],
        format: 'rgba32float',
        mipLevelCount: b.levels.length,
        usage: GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_DST,
      });
      b.levels.forEach((l, k) => device.queue.writeTexture({ texture: tex, mipLevel: k }, fromB64(l.data),
        { bytesPerRow: 16 * l.width, rowsPerImage: l.height }, [l.width, l.height]));
      layout.texture = { sampleType: 'unfilterable-float' };
      resource = tex.createView();
    } else if (b.kind === 'output') {
      output = device.createBuffer({ size: b.size, usage: U.STORAGE | U.COPY_SRC });
      layout.buffer = { type: 'storage' };
      resource = { buffer: output };
    }
    layouts[b.group].push(layout);
    entries[b.group].push({ binding: b.binding, resource });
  }
  const bgls = layouts.map((e) => device.createBindGroupLayout({ entries: e }));
  const pipeline = await device.createComputePipelineAsync({
    layout: device.createPipelineLayout({ bindGroupLayouts: bgls }),
    compute: { module, entryPoint: plan.entry },
  });
  const groups = bgls.map((layout, g) => device.createBindGroup({ layout, entries: entries[g] }));
  const pixels = plan.width * plan.height;
  const accum = device.createBuffer({ size: 16 * pixels, usage: U.STORAGE | U.COPY_SRC });
  const aUniform = device.createBuffer({ size: 16, usage: U.UNIFORM | U.COPY_DST });
  const dUniform = device.createBuffer({ size: 16, usage: U.UNIFORM | U.COPY_DST });
  const accModule = device.createShaderModule({ code: ACCUMULATE });
  const accPipeline = device.createComputePipeline({ layout: 'auto', compute: { module: accModule, entryPoint: 'main' } });
  const accGroup = device.createBindGroup({
    layout: accPipeline.getBindGroupLayout(0),
    entries: [{ binding: 0, resource: { buffer: output } }, { binding: 1, resource: { buffer: accum } },
      { binding: 2, resource: { buffer: aUniform } }],
  });
  const dispModule = device.createShaderModule({ code: DISPLAY });
  const dispPipeline = device.createComputePipeline({ layout: 'auto', compute: { module: dispModule, entryPoint: 'main' } });
  const packed = device.createBuffer({ size: 4 * pixels, usage: U.STORAGE | U.COPY_SRC });
  const dispGroup = device.createBindGroup({
    layout: dispPipeline.getBindGroupLayout(0),
    entries: [{ binding: 0, resource: { buffer: accum } }, { binding: 1, resource: { buffer: dUniform } },
      { binding: 2, resource: { buffer: packed } }],
  });
  const shown = device.createBuffer({ size: 4 * pixels, usage: GPUBufferUsage.MAP_READ | U.COPY_DST });
  const err = await device.popErrorScope();
  if (err) {
    preview.gpuError = 'WebGPU rejects the plan: ' + err.message;
    showGpuError(preview.gpuError);
    return;
  }
  showGpuError(null);
  preview.gpuError = null;
  const old = R;
  R = {
    plan, pipeline, groups, buffers, output, accum, aUniform, dUniform, accPipeline, accGroup, dispPipeline,
    dispGroup, packed, shown, pixels, sample: 0, total: plan.samples,
    camera: buffers.get(key(plan.camera.group, plan.camera.binding)),
  };
  preview.samples = 0;
  preview.generation = generation;
  preview.pipelines++;
  preview.total = plan.samples;
  const canvas = $('canvas');
  if (canvas.width !== plan.width || canvas.height !== plan.height) {
    canvas.width = plan.width;
    canvas.height = plan.height;
  }
  buildParams(plan);
  buildWgsl(plan);
  await applyView(true);
  restart();
  if (old) {
    old.output.destroy();
    old.accum.destroy();
    old.packed.destroy();
    for (const b of old.buffers.values()) b.buf.destroy();
  }
}

// Starts the accumulation again (a frame in flight no longer counts).
function restart() {
  if (!R) return;
  R.sample = 0;
  R.epoch = (R.epoch || 0) + 1;
  preview.samples = 0;
}

function frame() {
  requestAnimationFrame(frame);
  if (!R || busy || R.sample >= R.total) return;
  busy = true;
  const r = R;
  const s = r.sample;
  const epoch = r.epoch;
  const t0 = performance.now();
  const q = device.queue;
  q.writeBuffer(r.camera.buf, r.plan.camera.sample_offset, Uint32Array.of(s, 1));
  q.writeBuffer(r.aUniform, 0, Uint32Array.of(r.pixels, s === 0 ? 1 : 0, 0, 0));
  const du = new DataView(new ArrayBuffer(16));
  du.setUint32(0, r.plan.width, true);
  du.setUint32(4, r.plan.height, true);
  du.setFloat32(8, r.total / (s + 1), true);
  q.writeBuffer(r.dUniform, 0, du.buffer);
  const enc = device.createCommandEncoder();
  let pass = enc.beginComputePass();
  pass.setPipeline(r.pipeline);
  r.groups.forEach((g, k) => pass.setBindGroup(k, g));
  const [wx, wy] = r.plan.workgroup_size;
  pass.dispatchWorkgroups(Math.ceil(r.plan.width / wx), Math.ceil(r.plan.height / wy), 1);
  pass.end();
  pass = enc.beginComputePass();
  pass.setPipeline(r.accPipeline);
  pass.setBindGroup(0, r.accGroup);
  pass.dispatchWorkgroups(Math.ceil(r.pixels / 64));
  pass.end();
  pass = enc.beginComputePass();
  pass.setPipeline(r.dispPipeline);
  pass.setBindGroup(0, r.dispGroup);
  pass.dispatchWorkgroups(Math.ceil(r.pixels / 64));
  pass.end();
  enc.copyBufferToBuffer(r.packed, 0, r.shown, 0, 4 * r.pixels);
  q.submit([enc.finish()]);
  r.shown.mapAsync(GPUMapMode.READ).then(() => {
    const bytes = new Uint8ClampedArray(r.shown.getMappedRange().slice(0));
    r.shown.unmap();
    busy = false;
    if (R !== r) return;
    context.putImageData(new ImageData(bytes, r.plan.width, r.plan.height), 0, 0);
    if (r.epoch === epoch && r.sample === s) {
      r.sample = s + 1;
      preview.samples = r.sample;
    }
    preview.frameMs = performance.now() - t0;
    hud();
  }, (e) => {
    busy = false;
    note('frame: ' + e);
  });
}

// ---- The view: orbit and zoom; the server computes the camera bytes. ----

function viewQuery() {
  const v = preview.view;
  return `yaw=${v.yaw}&pitch=${v.pitch}&zoom=${v.zoom}`;
}

async function applyView(now) {
  const serial = ++preview.viewRequests;
  const r = await fetch('/api/view?' + viewQuery());
  if (!r.ok || !R) return;
  const v = await r.json();
  if (serial !== preview.viewRequests && !now) return; // a newer view is on its way
  if (!v.writes) return;
  for (const w of v.writes) {
    const b = R.buffers.get(key(w.group, w.binding));
    if (!b) continue;
    const data = fromB64(w.data);
    b.data.set(data.subarray(0, b.data.length));
    device.queue.writeBuffer(b.buf, 0, b.data);
  }
  preview.viewApplied = serial;
  restart();
}

// Sets the view (for tools and tests); resolves once its camera is written.
preview.setView = (v) => {
  preview.view = { yaw: +v.yaw || 0, pitch: +v.pitch || 0, zoom: +v.zoom || 1 };
  return applyView(true).then(() => true);
};

let viewTimer = null;
function viewChanged() {
  if (viewTimer) return;
  viewTimer = setTimeout(() => { viewTimer = null; applyView(false); }, 16);
}

function installOrbit() {
  const c = $('canvas');
  let drag = null;
  c.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY }; c.setPointerCapture(e.pointerId); });
  c.addEventListener('pointerup', () => { drag = null; });
  c.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x;
    const dy = e.clientY - drag.y;
    drag = { x: e.clientX, y: e.clientY };
    preview.view.yaw -= dx * 0.01;
    preview.view.pitch = Math.max(-1.5, Math.min(1.5, preview.view.pitch + dy * 0.01));
    viewChanged();
  });
  c.addEventListener('wheel', (e) => {
    e.preventDefault();
    preview.view.zoom = Math.max(0.05, Math.min(20, preview.view.zoom * Math.exp(e.deltaY * 0.001)));
    viewChanged();
  }, { passive: false });
  $('resetbtn').onclick = () => { preview.view = { yaw: 0, pitch: 0, zoom: 1 }; viewChanged(); };
}

// ---- Parameter controls: written into the parameter buffer, no rebuild. ----
// Every object's block lies in one uniform buffer, at `obj.params.offset`.

function writeParam(r, obj, p, value) {
  const b = r.buffers.get(key(obj.params.group, obj.params.binding));
  if (!b) return false;
  const dv = new DataView(b.data.buffer, b.data.byteOffset, b.data.byteLength);
  value.forEach((x, i) => {
    const at = obj.params.offset + p.offset + 4 * i;
    if (at + 4 > b.data.length) return;
    if (p.wgsl_type === 'i32') dv.setInt32(at, Math.round(x), true);
    else if (p.wgsl_type === 'u32') dv.setUint32(at, Math.max(0, Math.round(x)), true);
    else dv.setFloat32(at, x, true);
  });
  device.queue.writeBuffer(b.buf, 0, b.data);
  return true;
}

// The plan's objects: surface, parameter block (group, binding, offset) and parameter names.
preview.objects = () => (R ? R.plan.objects.map((o) => ({ index: o.index, surface: o.surface, params: o.params,
  parameters: o.parameters.map((p) => p.name) })) : []);

// Sets parameter `name` of object `object` (for tools and tests); true if it exists.
preview.setParam = (object, name, value) => {
  if (!R) return false;
  const obj = R.plan.objects[object];
  const p = obj && obj.parameters.find((q) => q.name === name);
  if (!p || !obj.params) return false;
  p.value = value.slice();
  overrides.set(`${object}/${obj.surface}/${name}`, p.value);
  const ok = writeParam(R, obj, p, p.value);
  restart();
  return ok;
};

function range(p, i) {
  const m = p.meta || {};
  const d = p.value[i];
  const lo = m.min !== undefined && m.min !== null ? m.min : Math.min(0, -2 * Math.abs(d));
  const hi = m.max !== undefined && m.max !== null ? m.max : Math.max(1, 2 * Math.abs(d));
  const step = m.step || (p.type === 'int' ? 1 : (hi - lo) / 200);
  return { lo, hi, step };
}

function buildParams(plan) {
  const root = $('params');
  root.textContent = '';
  $('writebtn').hidden = !plan.scene_file;
  for (const obj of plan.objects) for (const p of obj.parameters) p.scene = p.value.slice();
  for (const obj of plan.objects) {
    if (!obj.params || !obj.parameters.length) continue;
    const fs = document.createElement('fieldset');
    const lg = document.createElement('legend');
    lg.textContent = `object ${obj.index}: ${obj.surface.replace(/^obj\d+_/, '')}`;
    fs.append(lg);
    for (const p of obj.parameters) {
      const saved = overrides.get(`${obj.index}/${obj.surface}/${p.name}`);
      if (saved && saved.length === p.value.length) {
        p.value = saved.slice();
        writeParam(R, obj, p, p.value);
      }
      const choices = (p.meta && p.meta.choices) || [];
      const label = (p.meta && p.meta.label) || p.name;
      if (p.value.length === 1 && (choices.length || p.type === 'bool')) {
        // A choice (a wrap mode, an int with `choices`) is a drop-down of
        // its names; a bool is a check box.
        const row = document.createElement('label');
        row.className = 'param';
        const name = document.createElement('span');
        name.textContent = label;
        name.title = p.docs || `${p.type} ${p.name}`;
        let input;
        if (choices.length) {
          input = document.createElement('select');
          choices.forEach((c, k) => input.append(new Option(c, String(k))));
          input.value = String(Math.round(p.value[0]));
        } else {
          input = document.createElement('input');
          input.type = 'checkbox';
          input.checked = p.value[0] !== 0;
        }
        input.dataset.object = obj.index;
        input.dataset.param = p.name;
        input.dataset.component = 0;
        const read = () => (choices.length ? parseInt(input.value, 10) : (input.checked ? 1 : 0));
        input.addEventListener(choices.length ? 'change' : 'input', () => preview.setParam(obj.index, p.name, [read()]));
        row.append(name, input);
        fs.append(row);
        continue;
      }
      p.value.forEach((x, i) => {
        const row = document.createElement('label');
        row.className = 'param';
        const name = document.createElement('span');
        name.textContent = p.value.length > 1 ? `${label} ${(p.type === 'color' ? 'rgb' : 'xyzw')[i]}` : label;
        name.title = p.docs || `${p.type} ${p.name}`;
        const input = document.createElement('input');
        input.type = 'range';
        const { lo, hi, step } = range(p, i);
        Object.assign(input, { min: lo, max: hi, step, value: x });
        input.dataset.object = obj.index;
        input.dataset.param = p.name;
        input.dataset.component = i;
        const out = document.createElement('output');
        out.textContent = (+x).toPrecision(4);
        input.addEventListener('input', () => {
          const v = p.value.slice();
          v[i] = parseFloat(input.value);
          out.textContent = v[i].toPrecision(4);
          preview.setParam(obj.index, p.name, v);
        });
        row.append(name, input, out);
        fs.append(row);
      });
    }
    root.append(fs);
  }
}

function setArguments() {
  if (!R) return '';
  const args = [];
  for (const obj of R.plan.objects) {
    for (const p of obj.parameters) {
      const v = p.value.map((x) => +(+x).toPrecision(6));
      if (v.every((x, i) => x === +(+p.default[i]).toPrecision(6))) continue;
      // A choice (a wrap mode, an int with `choices`) is written by name,
      // a bool as `true` or `false`.
      const choices = (p.meta && p.meta.choices) || [];
      const text = v.length > 1 ? v.join(',') : p.type === 'bool' ? String(v[0] !== 0) : (choices[v[0]] ?? v[0]);
      args.push(`--set ${p.name}=${text}`);
    }
  }
  return args.join(' ');
}
preview.setArguments = setArguments;

// Writes the values that differ from the scene's into the scene file
// (only when asked; the server then rebuilds from the file).
preview.writeParams = async () => {
  if (!R) return { error: 'nothing rendered yet' };
  const params = [];
  for (const o of R.plan.objects) {
    for (const p of o.parameters) {
      if (p.value.some((x, i) => x !== p.scene[i])) params.push({ object: o.index, name: p.name, value: p.value });
    }
  }
  const r = await fetch('/api/write-params', { method: 'POST', body: JSON.stringify({ params }) });
  return r.json();
};

$('writebtn').onclick = async () => {
  const t = $('sets');
  t.hidden = false;
  const v = await preview.writeParams();
  t.value = v.error ? 'not written: ' + v.error : `wrote ${v.written} values into the scene file`;
};

$('setbtn').onclick = () => {
  const t = $('sets');
  t.hidden = false;
  t.value = setArguments() || '(every parameter has its scene value)';
  t.select();
  if (navigator.clipboard) navigator.clipboard.writeText(t.value).catch(() => {});
};

function buildWgsl(plan) {
  const sel = $('surface');
  const was = sel.value;
  sel.textContent = '';
  for (const o of plan.objects) {
    const opt = document.createElement('option');
    opt.value = o.function || '';
    opt.textContent = o.surface;
    sel.append(opt);
  }
  const all = document.createElement('option');
  all.value = '';
  all.textContent = 'the whole module';
  sel.append(all);
  if ([...sel.options].some((o) => o.value === was)) sel.value = was;
  const show = () => {
    const f = sel.value;
    const text = plan.wgsl;
    if (!f) {
      $('wgsl').textContent = text;
      return;
    }
    const at = text.indexOf('fn ' + f + '(');
    const end = at < 0 ? -1 : text.indexOf('\n}\n', at);
    $('wgsl').textContent = at < 0 ? text : text.slice(at, end < 0 ? undefined : end + 2);
  };
  sel.onchange = show;
  show();
}

// ---- Reading the image back, and the CPU reference. ----

// The current image: per pixel linear radiance (the mean of the samples so
// far) and the object id of the first sample, as little-endian f32, base64.
preview.readImage = async () => {
  if (!R) return null;
  const r = R;
  const n = r.sample;
  const read = device.createBuffer({ size: 16 * r.pixels, usage: GPUBufferUsage.MAP_READ | GPUBufferUsage.COPY_DST });
  const enc = device.createCommandEncoder();
  enc.copyBufferToBuffer(r.accum, 0, read, 0, 16 * r.pixels);
  device.queue.submit([enc.finish()]);
  await read.mapAsync(GPUMapMode.READ);
  const f = new Float32Array(read.getMappedRange().slice(0));
  read.unmap();
  read.destroy();
  const scale = n > 0 ? r.total / n : 0;
  for (let i = 0; i < f.length; i += 4) {
    f[i] *= scale;
    f[i + 1] *= scale;
    f[i + 2] *= scale;
  }
  return { samples: n, generation: preview.generation, width: r.plan.width, height: r.plan.height,
    data: toB64(new Uint8Array(f.buffer)) };
};

// The server's reference render of this view with these parameter values,
// compared with the page's image.
preview.reference = async () => {
  const img = await preview.readImage();
  const params = [];
  if (R) {
    for (const o of R.plan.objects) for (const p of o.parameters) params.push({ object: o.index, name: p.name, value: p.value });
  }
  const body = JSON.stringify({ image: img ? img.data : null, params });
  // The server's progress, polled while it renders: this render's tiles
  // done of its total (`preview.referenceProgress` keeps what was seen).
  const before = (await referenceProgress()) || { render: 0 };
  const seen = [];
  preview.referenceProgress = seen;
  const t0 = performance.now();
  const show = (p) => {
    if (!p || p.render <= before.render || !p.total) return;
    const last = seen[seen.length - 1];
    if (!last || last.render !== p.render || last.done !== p.done) seen.push(p);
    const pct = Math.floor((100 * p.done) / p.total);
    $('refprogress').textContent = `CPU reference: ${pct}% (${p.done}/${p.total} tiles), ` +
      `${((performance.now() - t0) / 1000).toFixed(1)} s`;
  };
  let polling = true;
  const poll = (async () => {
    while (polling) {
      show(await referenceProgress());
      await new Promise((res) => setTimeout(res, 50));
    }
  })();
  try {
    const r = await fetch('/api/reference?' + viewQuery(), { method: 'POST', body });
    return await r.json();
  } finally {
    polling = false;
    await poll;
    show(await referenceProgress());
  }
};

async function referenceProgress() {
  try {
    const r = await fetch('/api/reference/progress');
    return r.ok ? await r.json() : null;
  } catch (e) {
    return null;
  }
}

$('refbtn').onclick = async () => {
  const btn = $('refbtn');
  btn.disabled = true;
  btn.textContent = 'rendering on the CPU…';
  try {
    const v = await preview.reference();
    $('reference').hidden = false;
    $('cpu').src = 'data:image/png;base64,' + v.png;
    if (v.diff_png) $('diff').src = 'data:image/png;base64,' + v.diff_png;
    $('flipbtn').disabled = !v.diff_png;
    const p = v.parity;
    $('parity').textContent = p
      ? `CPU reference, ${v.seconds.toFixed(2)} s. Off by more than 1/255: ${(100 * p.over_share).toFixed(2)}% ` +
        `of ${p.pixels} pixels; max ${p.max.toFixed(4)}, rms ${p.rms.toFixed(4)}, FLIP ${p.flip.toFixed(4)}; ` +
        `${p.silhouette} silhouette pixels ` +
        `(compared at ${preview.samples}/${preview.total} samples)`
      : `CPU reference, ${v.seconds.toFixed(2)} s`;
  } finally {
    btn.textContent = 'CPU reference';
    btn.disabled = false;
  }
};

$('flipbtn').onclick = () => {
  const cpu = $('cpu');
  const diff = $('diff');
  const showDiff = diff.hidden;
  diff.hidden = !showDiff;
  cpu.hidden = showDiff;
  $('flipbtn').textContent = showDiff ? 'reference' : 'flip';
};

init().then(connect, (e) => {
  preview.gpuError = String(e);
  showGpuError(preview.gpuError);
  connect();
});
