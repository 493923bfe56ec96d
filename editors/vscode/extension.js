// Starts `blc lsp` (the command in the setting bl.server.command) for .bl files.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const [command, ...args] = vscode.workspace.getConfiguration("bl").get("server.command");
  client = new LanguageClient("blc", "blc language server",
    { command, args },
    { documentSelector: [{ scheme: "file", language: "bl" }] });
  client.start();
  context.subscriptions.push({ dispose: () => client && client.stop() });
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
