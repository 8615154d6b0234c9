// JSON for a decoded message: what JSON.stringify cannot write (BigInt, typed arrays, NaN).
// BigInt within 2^53 as a number, beyond as a string; typed arrays as plain arrays; non-finite
// floats as {"$float": "NaN" | "Infinity" | "-Infinity"}. Shared by decode_mcap.mjs and
// decode_cdr.mjs.
export function plain(value) {
  if (typeof value === "bigint") {
    return value >= BigInt(Number.MIN_SAFE_INTEGER) && value <= BigInt(Number.MAX_SAFE_INTEGER)
      ? Number(value) : value.toString();
  }
  if (typeof value === "number") {
    return Number.isFinite(value) ? value : { $float: String(value) };
  }
  if (ArrayBuffer.isView(value)) {
    return Array.from(value, plain);
  }
  if (Array.isArray(value)) {
    return value.map(plain);
  }
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}
