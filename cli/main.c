/* rebsim program: subcommand dispatch.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "rebsim/rebsim.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
    int polls_signals; /* stops cleanly on SIGINT/SIGTERM (cli_interrupted): every command that writes
                          files; bearing only prints and dies by them */
} command;

static const command commands[] = {
    {"generate", cmd_generate, "make a hybrid bearing-fault signal with ground truth (Sec. 2)", 1},
    {"bearing", cmd_bearing, "print characteristic orders and frequencies of a bearing", 0},
    {"analyze", cmd_analyze, "spectrum, envelope, markers, order tracking of a signal (Sec. 3)", 1},
    {"speed", cmd_speed, "shaft speed from the vibration itself (tacholess), markers, error", 1},
    {"map", cmd_map, "spectrogram, rpm-frequency and rpm-order maps, order tracks (run-ups)", 1},
    {"pulse", cmd_pulse, "select, inspect and trim a base pulse from hammer hits (Sec. 2.2)", 1},
    {"paper", cmd_paper, "reproduce the paper's case study: every figure and a report", 1},
    {"dataset", cmd_dataset, "labelled datasets at scale: threads, MPI, HDF5, resumable", 1},
    {"kurtogram", cmd_kurtogram, "fast kurtogram: the most impulsive band of a signal (Antoni 2007)", 0},
    {"diagnose", cmd_diagnose, "which bearing fault a record shows: class scores and a verdict", 0},
    {"evaluate", cmd_evaluate, "Monte-Carlo detection curves (Pd, Pfa, ROC) of methods on the model", 1},
    {NULL, NULL, NULL, 0},
};


static void usage(FILE *f)
{
    fprintf(f, "rebsim %s - hybrid model of rolling-element bearing vibration (Jablonski 2022)\n\n"
               "usage: rebsim <command> [options]\n       rebsim <command> --help\n\ncommands:\n",
            reb_version());
    for (const command *c = commands; c->name; c++) fprintf(f, "  %-10s %s\n", c->name, c->summary);
    fprintf(f, "\noptions:\n  --help     this text\n  --version  print the version\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return REB_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return REB_EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("rebsim %s\n", reb_version());
        return REB_EXIT_OK;
    }
    for (const command *c = commands; c->name; c++)
        if (strcmp(argv[1], c->name) == 0) {
            if (c->polls_signals) cli_interrupt_install();
            int status = c->run(argc - 1, argv + 1);
            cli_interrupt_finish(); /* after the command unwound: end by the signal it received */
            return status;
        }
    cli_error(NULL, "unknown command '%s' (see 'rebsim --help')", argv[1]);
    return REB_EXIT_USAGE;
}
