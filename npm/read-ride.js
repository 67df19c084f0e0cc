// @ts-check
// `readRide(files)`: ride files (browser `File`s, or `{name, bytes}` in Node) to the wasm reader.

/** @typedef {Blob & { name?: string }} NamedBlob */
/** @typedef {{ name: string, bytes: ArrayBuffer | ArrayBufferView }} NamedBytes */
/** @typedef {NamedBlob | NamedBytes} RideFile */

/**
 * The bytes of one file.
 * @param {RideFile} file
 * @returns {Promise<Uint8Array>}
 */
async function bytesOf(file) {
  // A Blob first: newer browsers give Blob a `bytes()` method, so `"bytes" in file` is no test.
  if (file instanceof Blob) return new Uint8Array(await file.arrayBuffer());
  const b = file.bytes;
  return ArrayBuffer.isView(b)
    ? new Uint8Array(b.buffer, b.byteOffset, b.byteLength)
    : new Uint8Array(b);
}

/**
 * Makes `readRide` over one wasm module's `readRideBytes`.
 * @template R
 * @param {(names: string[], files: Uint8Array[]) => R} readRideBytes
 * @returns {(files: RideFile | Iterable<RideFile> | ArrayLike<RideFile>) => Promise<R>}
 */
export function makeReadRide(readRideBytes) {
  return async (files) => {
    const list =
      files instanceof Blob || ("bytes" in files && !(Symbol.iterator in files))
        ? [/** @type {RideFile} */ (files)]
        : Array.from(/** @type {Iterable<RideFile>} */ (files));
    const names = list.map((f, i) => f.name ?? `file ${i + 1}`);
    const bytes = await Promise.all(list.map(bytesOf));
    return readRideBytes(names, bytes);
  };
}
