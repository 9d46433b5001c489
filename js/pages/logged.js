// The plugins' console errors (they start "kiln:"), recorded as they are logged, for the pages
// that report them (three-page.js, babylon-page.js: counted per variant in the title, all of
// them on <body data-errors>, which a bad file's test reads). Imported first, so that it is in
// place before a plugin runs.
export const logged = [];
const consoleError = console.error.bind(console);
console.error = (...args) => {
  const message = args.map(String).join(' ');
  if (message.startsWith('kiln:')) logged.push(message);
  consoleError(...args);
};
