"""Request and response shapes of the HTTP API (pydantic), so /docs documents them."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

FrameName = Literal["auto", "feedback", "guidance"]
Modality = Literal["words", "buttons", "both"]
ActionName = Literal["left", "right", "grasp", "release"]
ColourName = Literal["red", "green", "blue"]

MAX_NAME_LENGTH = 100


class StateIn(BaseModel):
    """A world state written out: the arm's position, the held cube and four stacks."""

    model_config = ConfigDict(extra="forbid")
    arm: int = Field(ge=0, le=3, description="Arm position, 0 (teacher's left) to 3.")
    held: ColourName | None = Field(None, description="The cube in the gripper, or null.")
    stacks: list[list[ColourName]] = Field(
        min_length=4, max_length=4, description="Four stacks of cubes, each listed bottom first."
    )


class StateOut(BaseModel):
    index: int = Field(description="The state's number, 0..623.")
    arm: int
    held: ColourName | None
    stacks: list[list[ColourName]]


class SessionCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    frame: FrameName = Field(description="What the teacher's words mean: feedback "
                             "(correct/wrong), guidance (which action to do next), or auto: "
                             "the robot works it out with the task (see `belief.frames`).")
    modality: Modality = Field(description="How the teacher answers: spoken words, the "
                               "frame's known buttons (every frame's with auto), or both.")
    name: str | None = Field(None, max_length=MAX_NAME_LENGTH)
    reuse_from: str | None = Field(
        None, description="A session whose learnt words this session reuses. The words carry "
        "their frame: the new session is taught in it (with auto, or the same frame named), "
        "and an auto session's words can be reused once its frame is settled."
    )
    seed: int | None = Field(None, ge=0, lt=2**63, description="Seeds the start state and the "
                             "robot's choices; random when omitted.")
    secret_goal: int | StateIn | None = Field(
        None, description="The goal the teacher has in mind (index or state). Stored for an "
        "honest progress measure; never given to the learner.",
    )
    action_selection: str | None = Field(
        None, description="How the robot chooses its actions (see /api/config's "
        "`action_selections`); the server's default when omitted.",
    )

    @field_validator("name")
    @classmethod
    def _strip(cls, v: str | None) -> str | None:
        if v is not None:
            v = v.strip()
            if not v:
                raise ValueError("a session name cannot be empty")
        return v


class SessionRename(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=MAX_NAME_LENGTH)

    @field_validator("name")
    @classmethod
    def _strip(cls, v: str) -> str:
        v = v.strip()
        if not v:
            raise ValueError("a session name cannot be empty")
        return v


class GoalProbability(BaseModel):
    goal: StateOut
    p: float


class TeacherReliability(BaseModel):
    """What the robot believes of the teacher, mixed over its belief in the task."""

    agreement: float = Field(description="The share of your answers that agree with the task "
                             "the robot believes (so with each other): 0.96 reads 'your answers "
                             "agree with each other 96 % of the time'.")
    word_error: float = Field(description="The believed rate at which a word means what the task "
                              "does not (the frames' alpha, learnt).")
    button_error: float = Field(description="The same for a known button pressed alone.")
    words: int = Field(description="Answers with a word.")
    buttons: int = Field(description="Answers with a button alone.")
    shown: bool = Field(description="False while the number is mostly the robot's prior: fewer "
                        "than 10 answers, or 'I can't tell yet' above one half.")


class Belief(BaseModel):
    top: list[GoalProbability] = Field(description="The 5 most likely goals, most likely first.")
    confidence: float = Field(description="The probability of the most likely goal.")
    unknown: float = Field(description="Posterior mass of 'the signals carry no meaning yet': "
                           "I can't tell yet.")
    torn: list[GoalProbability] = Field(
        default_factory=list, description="Once the answers stop moving the belief and no goal "
        "is above 0.9: the 2 or 3 goals the robot cannot tell apart yet (empty otherwise); it "
        "then makes the move that separates them best.")
    torn_count: int = Field(0, description="How many goals it is torn between (more than "
                            "`torn` lists when several are tied).")
    frames: dict[str, float] = Field(
        default_factory=dict, description="q(frame): how the robot thinks the teacher teaches "
        "(1 for the session's known frame).")
    settled_frame: str | None = Field(
        None, description="The frame the robot reads the teacher in: the session's known "
        "frame, or with auto the one it believes at 0.99 or more; null while it is still "
        "working it out (then either way of teaching is welcome).")
    reliability: TeacherReliability | None = Field(None, description="What the robot believes of "
                                                   "the teacher (null before it is computed).")


class BeliefPoint(BaseModel):
    step: int = Field(description="Answered steps when this was measured (1 after step 0).")
    confidence: float
    secret_p: float | None


class Shown(BaseModel):
    """What the robot did when asked to show its goal."""

    start: StateOut
    actions: list[ActionName]
    goal: StateOut


class Session(BaseModel):
    id: str
    name: str
    frame: FrameName
    modality: Modality
    seed: int
    step: int = Field(description="Steps answered so far; answer the current action with this "
                      "number as `step`.")
    previous_state: StateOut = Field(description="The state before the action just performed.")
    action: ActionName = Field(description="The action the robot just performed, awaiting an answer.")
    state: StateOut = Field(description="The state the action led to.")
    belief: Belief
    buttons: list[str] = Field(description="The buttons this session accepts (empty: words only).")
    words: bool = Field(description="Whether this session accepts recordings.")
    reused_from: str | None
    action_selection: str = Field(description="How the robot chooses its actions.")
    secret_goal: StateOut | None
    secret_p: float | None = Field(description="The learner's probability of the secret goal.")
    belief_history: list[BeliefPoint]
    created: float
    updated: float
    shown: Shown | None = Field(None, description="Only in the answer to POST .../goal.")


class SessionSummary(BaseModel):
    id: str
    name: str
    frame: FrameName
    modality: Modality
    step: int
    reused_from: str | None
    confidence: float | None = Field(description="After the last answered step (null before).")
    created: float
    updated: float
    owner: str | None = Field(None, description="The account it belongs to (in a study's list).")


class Step(BaseModel):
    n: int
    action: ActionName
    previous_state: StateOut
    state: StateOut
    button: str | None
    has_audio: bool
    audio_url: str | None
    meaning: str = Field(description="The meaning the robot believes it had (a known button's "
                         "own, see `known`).")
    meaning_p: dict[str, float] = Field(description="p(meaning | step) as the robot believes it; "
                                        "for a known button pressed alone, its trust in this "
                                        "teacher's press, not a guess of the button.")
    known: bool = Field(False, description="A known button pressed alone: `meaning` is the "
                        "button's, known, not guessed.")
    mistake: float | None = Field(None, description="The robot's belief that this answer was a "
                                  "mistake (it contradicts the task the robot believes).")
    flagged: bool = Field(False, description="The robot believes this answer was a mistake "
                          "(mistake > 0.5, once it knows the teacher): undo withdraws the latest.")
    confidence: float = Field(description="The top goal probability right after this step.")
    secret_p: float | None
    time: float


class Undo(BaseModel):
    model_config = ConfigDict(extra="forbid")
    step: int = Field(ge=0, description="The session's current `step`; its latest answer "
                      "(step - 1) is withdrawn.")


class Limits(BaseModel):
    max_upload_bytes: int
    max_import_bytes: int
    max_audio_seconds: float
    max_name_length: int


class Config(BaseModel):
    version: str
    frames: dict[str, list[str]] = Field(description="Each frame's meanings (= its buttons).")
    actions: list[str]
    colours: list[str]
    modalities: list[str]
    action_selections: list[str] = Field(description="The robot's ways of choosing actions.")
    default_action_selection: str
    n_states: int
    limits: Limits
    viser_port: int | None = Field(description="The 3D scene's port (null when disabled).")
    auth: dict = Field(default_factory=dict, description="Sign-in: `sign_up` (visitors may "
                       "make accounts), `loopback` (the printed URL signs the owner in), "
                       "`keep_audio` (this server keeps recordings).")


class Problem(BaseModel):
    detail: str = Field(description="What went wrong, in a sentence for the person.")
