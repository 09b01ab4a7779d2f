# An Open Job Description job template: frames First to Last of an animated scene, one task
# each, by `radiant render --frame`, with `radiant` on PATH:
#
#   openjd run deploy/openjd/radiant-frames.yaml --step Render \
#     -p Scene=$PWD/scene.gltf -p OutDir=$PWD/frames -p First=0 -p Last=47 \
#     -p "RenderOptions=--fps 24 --width 640 --height 360"
#
# Frame K is posed at K / fps seconds and written to OutDir/frame-KKKK.exr.
specificationVersion: jobtemplate-2023-09
name: radiant frames {{Param.First}}-{{Param.Last}}
parameterDefinitions:
  - name: Scene
    type: PATH
    objectType: FILE
    dataFlow: IN
  - name: OutDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
  - name: First
    type: INT
    default: 0
    minValue: 0
  - name: Last
    type: INT
    default: 23
    minValue: 0
  - name: RenderOptions
    type: STRING
    default: "--fps 24"
steps:
  - name: Render
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: INT
          range: "{{Param.First}}-{{Param.Last}}"
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Run}}"]
      embeddedFiles:
        - name: Run
          type: TEXT
          data: |
            set -euo pipefail
            mkdir -p "{{Param.OutDir}}"
            radiant render "{{Param.Scene}}" {{Param.RenderOptions}} \
              --frame {{Task.Param.Frame}} -o "{{Param.OutDir}}/frame-####.exr"
