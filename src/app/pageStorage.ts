/**
 * The localStorage of `scope` (the page's global by default, or the App's window), or null where
 * reading it throws (some sandboxed iframes, storage blocked by the user) or it is absent. The one place that guards the access; callers guard their own
 * getItem / setItem (quota).
 */
export function pageStorage(scope: { readonly localStorage?: Storage } = globalThis): Storage | null {
  try {
    return scope.localStorage ?? null;
  } catch {
    return null;
  }
}
