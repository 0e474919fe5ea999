// Installed once in the page that shade-browser opens. Every function
// returns a JSON string, so that Runtime.evaluate hands back one value.
(() => {
  const state = { device: null, lost: null, uncaptured: [] };

  function fromBase64(s) {
    const bin = atob(s);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return bytes;
  }

  function toBase64(bytes) {
    let s = '';
    for (let i = 0; i < bytes.length; i += 0x8000) {
      s += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    }
    return btoa(s);
  }

  function messages(info) {
    return info.messages.map((m) => ({ kind: m.type, line: m.lineNum, column: m.linePos, text: m.message }));
  }

  window.shadeInit = async () => {
    if (!navigator.gpu) {
      return JSON.stringify({ error: 'navigator.gpu is missing (WebGPU disabled, or not a secure context)' });
    }
    const adapter = await navigator.gpu.requestAdapter();
    if (!adapter) return JSON.stringify({ adapter: null });
    const device = await adapter.requestDevice();
    state.device = device;
    device.lost.then((info) => {
      state.lost = `${info.reason}: ${info.message}`;
    });
    device.onuncapturederror = (ev) => {
      if (state.uncaptured.length < 16) state.uncaptured.push(ev.error.message);
    };
    const i = adapter.info || {};
    const fallback = i.isFallbackAdapter ?? adapter.isFallbackAdapter ?? false;
    return JSON.stringify({
      adapter: {
        vendor: i.vendor || '',
        architecture: i.architecture || '',
        device: i.device || '',
        description: i.description || '',
        fallback: !!fallback,
      },
    });
  };

  window.shadeCompile = async (codes) => {
    const device = state.device;
    const out = [];
    for (const code of codes) {
      device.pushErrorScope('validation');
      const module = device.createShaderModule({ code });
      const info = await module.getCompilationInfo();
      await device.popErrorScope();
      out.push(messages(info));
    }
    return JSON.stringify(out);
  };

  window.shadeRun = async (job) => {
    const device = state.device;
    if (state.lost) return JSON.stringify({ error: `device lost: ${state.lost}` });
    const scopes = ['out-of-memory', 'internal', 'validation'];
    for (const s of scopes) device.pushErrorScope(s);
    const popAll = async () => {
      const errors = [];
      for (let i = 0; i < scopes.length; i++) {
        const e = await device.popErrorScope();
        if (e) errors.push(e.message);
      }
      return errors;
    };
    const module = device.createShaderModule({ code: job.wgsl });
    const info = await module.getCompilationInfo();
    const errors = info.messages.filter((m) => m.type === 'error');
    if (errors.length) {
      await popAll();
      return JSON.stringify({ compile: errors.map((m) => `${m.lineNum}:${m.linePos}: ${m.message}`).join('\n') });
    }
    // The layout is the job's resources, as the wgpu runner makes it: a
    // binding the entry point does not read is still bound (an 'auto'
    // layout would leave it out and refuse the bind group).
    const layoutEntries = new Map();
    for (const r of job.resources) {
      if (!layoutEntries.has(r.group)) layoutEntries.set(r.group, []);
      let entry = { binding: r.binding, visibility: GPUShaderStage.COMPUTE };
      if (r.kind === 'uniform') entry.buffer = { type: 'uniform' };
      else if (r.kind === 'storage') entry.buffer = { type: r.read_only ? 'read-only-storage' : 'storage' };
      else entry.texture = { sampleType: 'unfilterable-float', viewDimension: '2d' };
      layoutEntries.get(r.group).push(entry);
    }
    const groupCount = Math.max(-1, ...layoutEntries.keys()) + 1;
    const bindGroupLayouts = [];
    for (let g = 0; g < groupCount; g++) {
      bindGroupLayouts.push(device.createBindGroupLayout({ entries: layoutEntries.get(g) || [] }));
    }
    let pipeline;
    try {
      pipeline = await device.createComputePipelineAsync({
        layout: device.createPipelineLayout({ bindGroupLayouts }),
        compute: { module, entryPoint: job.entry },
      });
    } catch (e) {
      await popAll();
      return JSON.stringify({ error: `creating the compute pipeline: ${e.message}` });
    }
    const owned = [];
    const readback = [];
    const groups = new Map();
    for (const r of job.resources) {
      let resource;
      if (r.kind === 'uniform' || r.kind === 'storage') {
        const data = fromBase64(r.data);
        const align = r.kind === 'uniform' ? 16 : 4;
        const size = Math.max(align, Math.ceil(data.length / align) * align);
        let usage = (r.kind === 'uniform' ? GPUBufferUsage.UNIFORM : GPUBufferUsage.STORAGE) | GPUBufferUsage.COPY_DST;
        const writable = r.kind === 'storage' && !r.read_only;
        if (writable) usage |= GPUBufferUsage.COPY_SRC;
        const buffer = device.createBuffer({ size, usage, mappedAtCreation: true });
        new Uint8Array(buffer.getMappedRange()).set(data);
        buffer.unmap();
        owned.push(buffer);
        if (writable) readback.push({ buffer, size, len: data.length });
        resource = { buffer };
      } else {
        const levels = r.levels;
        const texture = device.createTexture({
          size: [levels[0].width, levels[0].height],
          format: 'rgba32float',
          mipLevelCount: levels.length,
          usage: GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_DST,
        });
        levels.forEach((l, k) => {
          device.queue.writeTexture(
            { texture, mipLevel: k },
            fromBase64(l.data),
            { bytesPerRow: l.width * 16, rowsPerImage: l.height },
            [l.width, l.height],
          );
        });
        owned.push(texture);
        resource = texture.createView();
      }
      if (!groups.has(r.group)) groups.set(r.group, []);
      groups.get(r.group).push({ binding: r.binding, resource });
    }
    const encoder = device.createCommandEncoder();
    const pass = encoder.beginComputePass();
    pass.setPipeline(pipeline);
    const maxGroup = Math.max(-1, ...groups.keys());
    for (let g = 0; g <= maxGroup; g++) {
      const layout = bindGroupLayouts[g];
      pass.setBindGroup(g, device.createBindGroup({ layout, entries: groups.get(g) || [] }));
    }
    pass.dispatchWorkgroups(job.workgroups[0], job.workgroups[1], job.workgroups[2]);
    pass.end();
    const staging = readback.map((r) => {
      const s = device.createBuffer({ size: r.size, usage: GPUBufferUsage.MAP_READ | GPUBufferUsage.COPY_DST });
      encoder.copyBufferToBuffer(r.buffer, 0, s, 0, r.size);
      owned.push(s);
      return s;
    });
    device.queue.submit([encoder.finish()]);
    const runErrors = await popAll();
    if (runErrors.length) {
      owned.forEach((o) => o.destroy());
      return JSON.stringify({ error: runErrors.join('\n') });
    }
    const outputs = [];
    for (let k = 0; k < staging.length; k++) {
      await staging[k].mapAsync(GPUMapMode.READ);
      outputs.push(toBase64(new Uint8Array(staging[k].getMappedRange()).slice(0, readback[k].len)));
      staging[k].unmap();
    }
    owned.forEach((o) => o.destroy());
    if (state.lost) return JSON.stringify({ error: `device lost: ${state.lost}` });
    return JSON.stringify({ outputs });
  };
})();
'installed';
